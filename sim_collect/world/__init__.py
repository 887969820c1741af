"""The hand's world in MuJoCo: object catalog (:mod:`.catalog`), scene MJCF (:mod:`.scene`), the tactile,
suction and motor sensor models (:mod:`.sensors`), contact probes (:mod:`.probes`), the grasp environment
(:mod:`.env`: approach, close, observe), primitive approach poses (:mod:`.primitives`), the Kinect-like depth
camera (:mod:`.depth_camera`), offscreen rendering (:mod:`.render`) and the hand README's picture
(:mod:`.hand_picture`).

May import: :mod:`graspprim.sim_collect.hand`. Nothing here knows about labels, datasets or models.
"""
