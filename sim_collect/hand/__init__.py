"""The soft hand: its parameters (:mod:`.config`, paper 004's dimensions) and the MJCF generated from them
(:mod:`.mjcf`). The committed ``soft_hand.xml`` and ``scene.xml`` beside them are that generator's output
(Menagerie layout, with the README giving each value's source).

May import: :mod:`graspprim.sim_collect.errors` only.
"""
