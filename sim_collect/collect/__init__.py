"""Physics-labelled data collection: the lift-and-hold trial (:mod:`.holding`), oracle labels for every frame
of a closing (:mod:`.oracle`), one execution as an episode (:mod:`.episode`), the paper's nominal primitive
rule (:mod:`.rule`), the collection loop over local processes or Ray into a LeRobot v3.0 dataset
(:mod:`.loop`), the first-hold sanity plot and the ``grasp`` / ``collect`` commands (:mod:`.cli`).

May import: :mod:`graspprim.sim_collect.world` and below, :mod:`graspprim.features` (the depth view's grasp
selection), :mod:`graspprim.dataset` (the data contract it writes).
"""
