"""What a person reads: an episode's and a run's files (``outputs``),
the run's summary and its verdicts, the report, and the figures (Pillow's drawing and
charts, the trajectory picture, the run's figures, and matplotlib's animation, sweep and
inference figures). Reports read results; they run nothing."""
