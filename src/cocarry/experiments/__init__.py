"""Episodes, batches of them, and what a person reads of them, in three rooms:

- :mod:`cocarry.experiments.episode`: one episode (the loop, its result, trace, metrics,
  progress watch and folder names);
- :mod:`cocarry.experiments.batches`: many episodes (the paper's protocol, workers,
  sweep, stress suite, inference evaluation);
- :mod:`cocarry.experiments.reports`: the files, summary, verdicts, report and figures.

Imports go one way: batches and reports use the episode; batches hand results to the
reports; the episode imports neither (docs/architecture.md).
"""
