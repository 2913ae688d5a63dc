"""Settings for the whole suite.

Property tests draw the same examples on every run (``derandomize``): the same code
gives the same result, here and in CI. ``pytest --hypothesis-profile explore`` draws new
examples each run, a thousand a test, to look for what the fixed ones miss (a border
vector with subnormal parts was found that way).
"""

from hypothesis import settings

settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=1000, deadline=None)
settings.load_profile("repeatable")
