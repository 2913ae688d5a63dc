"""Many episodes: what to run (:mod:`~cocarry.experiments.batches.specs`), the paper's
protocol, the worker processes and their pool, the sweep, the stress suite with its
generated rooms and buildings, the inference's evaluation and the parameters' listing.
Batches run episodes and hand their results to the reports; no episode imports a batch."""
