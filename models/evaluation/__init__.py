"""Evaluation of the stop classifiers: episode-grouped and leave-objects-out cross-validation (:mod:`.cv`),
metrics and stop-at-first-positive outcome rates (:mod:`.metrics`), the information ceiling of an input set
(:mod:`.ceiling`), the hold-ability policy with its threshold tuned in inner folds (:mod:`.hold_policy`), the
model card's CV summary (:mod:`.card_cv`), and the ``graspprim report`` report (:mod:`.report`,
:mod:`.html`, :mod:`.plots`, :mod:`.cli`).

May import: :mod:`graspprim.models` (the estimators and features) and :mod:`graspprim.dataset`. The
estimators never import from here; the ``train`` command (:mod:`graspprim.models.cli`) sits above both.
"""
