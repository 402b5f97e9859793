"""Scoring detectors against ground truth (``metrics``), reading evaluation data sets
(``dataset``), timing them (``bench``), perturbing frames for robustness checks
(``perturb``) and printing the results as tables (``tables``)."""
