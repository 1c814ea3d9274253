"""Intent recognition: the paper's network, its baselines, training, evaluation, online scoring.

Heavy modules (torch) are imported only by the modules that build or run a network.
"""

DEFAULT_RATE_HZ = 30.0
DEFAULT_WINDOW = 30  # samples at DEFAULT_RATE_HZ: 1 s
DEFAULT_MAX_CANDIDATES = 6
# The baselines' defaults, here so that their plugin options (default_plugins) read them
# without importing the models.
DWELL_THRESHOLD_S = 0.5  # dwell: a longer run of gaze on the object means intent
DWELL_RATIO_ON = 1.0  # dwell: gaze inside the circle around the box is on the object
NEAREST_SCALE = 0.05  # nearest: distance over the scene diagonal at which p falls to 1/e
