"""Scoring detectors against ground truth (``metrics``), reading evaluation data sets
(``dataset``), timing them (``bench``) and printing the results as tables (``tables``)."""
