"""One router per resource of the HTTP API: health, models, stop (one group and a batch), the WebSocket
stream, grasp selection and the planners."""
