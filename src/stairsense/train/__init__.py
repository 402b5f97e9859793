"""Training the learned methods from labelled data sets (``stairsense sim`` folders)."""
