"""Measurements of purl_gym's own hot paths against the references they are judged by.

One module per benchmark; the ``purl-gym bench`` commands call them and print the results.
"""
