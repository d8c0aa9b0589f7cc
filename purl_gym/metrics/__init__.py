"""Performance measures of mobile manipulators.

* :mod:`purl_gym.metrics.mobility`: the PURL-II platform mobility, eq. (28), and the
  planner weights of eq. (30).
"""
