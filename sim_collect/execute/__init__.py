"""Closed-loop evaluation: stop policies (:mod:`.policies` names them; the interface :mod:`.policy_base`, the
baselines :mod:`.baselines` with the force-limit rule and the oracle, learned models in process or over the
service :mod:`.learned`, the slip reflex :mod:`.reflex`), trials that see, close, stop, lift and score
(:mod:`.executor`), the primitive from the trial's depth view (:mod:`.grasp_view`), the paper's cup experiment
(:mod:`.cup_experiment`), the run's summary
(:mod:`.summary`), report (:mod:`.report`) and rendered frames (:mod:`.grasp_frames`), and ``graspprim
execute`` (:mod:`.cli`).

May import: everything upstream -- the world, collection (the same lift-and-hold scoring as the labels),
datasets, models and the service. Nothing imports from here but the top-level CLI and demo.
"""
