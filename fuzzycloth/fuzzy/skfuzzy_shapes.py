"""skfuzzy's membership functions (skfuzzy.membership.generatemf, scikit-fuzzy 0.5.0), their
arithmetic repeated operation for operation, so that a rule file's terms are sampled exactly as
skfuzzy samples them without importing skfuzzy: its package imports scipy (and through
skfuzzy.control networkx), which validating a rule file does not need. skfuzzy is still what
compiles and evaluates a system (fuzzy.compile); tests/fuzzy/test_skfuzzy_shapes.py holds each
function here equal to skfuzzy's, bit for bit, on hypothesis' inputs.

scikit-fuzzy is Copyright (c) 2012, the scikit-fuzzy team, under the BSD 3-clause licence.
"""
from __future__ import annotations

import numpy as np


def trimf(x, abc):
    assert len(abc) == 3, 'abc parameter must have exactly three elements.'
    a, b, c = np.r_[abc]
    assert a <= b and b <= c, 'abc requires the three elements a <= b <= c.'
    y = np.zeros(len(x))
    if a != b:
        idx = np.nonzero(np.logical_and(a < x, x < b))[0]
        y[idx] = (x[idx] - a) / float(b - a)
    if b != c:
        idx = np.nonzero(np.logical_and(b < x, x < c))[0]
        y[idx] = (c - x[idx]) / float(c - b)
    idx = np.nonzero(x == b)
    y[idx] = 1
    return y


def trapmf(x, abcd):
    assert len(abcd) == 4, 'abcd parameter must have exactly four elements.'
    a, b, c, d = np.r_[abcd]
    assert a <= b and b <= c and c <= d, 'abcd requires the four elements a <= b <= c <= d.'
    y = np.ones(len(x))
    idx = np.nonzero(x <= b)[0]
    y[idx] = trimf(x[idx], np.r_[a, b, b])
    idx = np.nonzero(x >= c)[0]
    y[idx] = trimf(x[idx], np.r_[c, c, d])
    idx = np.nonzero(x < a)[0]
    y[idx] = np.zeros(len(idx))
    idx = np.nonzero(x > d)[0]
    y[idx] = np.zeros(len(idx))
    return y


def gaussmf(x, mean, sigma):
    return np.exp(-((x - mean)**2.) / (2 * sigma**2.))


def gauss2mf(x, mean1, sigma1, mean2, sigma2):
    assert mean1 <= mean2, 'mean1 <= mean2 is required.  See docstring.'
    y = np.ones(len(x))
    idx1 = x <= mean1
    idx2 = x > mean2
    y[idx1] = gaussmf(x[idx1], mean1, sigma1)
    y[idx2] = gaussmf(x[idx2], mean2, sigma2)
    return y


def gbellmf(x, a, b, c):
    return 1. / (1. + np.abs((x - c) / a) ** (2 * b))


def sigmf(x, b, c):
    return 1. / (1. + np.exp(- c * (x - b)))


def dsigmf(x, b1, c1, b2, c2):
    return sigmf(x, b1, c=c1) - sigmf(x, b2, c=c2)


def psigmf(x, b1, c1, b2, c2):
    return sigmf(x, b1, c1) * sigmf(x, b2, c2)


def pimf(x, a, b, c, d):
    y = np.ones(len(x))
    assert a <= b and b <= c and c <= d, 'a <= b <= c <= d is required.'
    idx = x <= a
    y[idx] = 0
    idx = np.logical_and(a <= x, x <= (a + b) / 2.)
    y[idx] = 2. * ((x[idx] - a) / (b - a)) ** 2.
    idx = np.logical_and((a + b) / 2. < x, x <= b)
    y[idx] = 1 - 2. * ((x[idx] - b) / (b - a)) ** 2.
    idx = np.logical_and(c <= x, x < (c + d) / 2.)
    y[idx] = 1 - 2. * ((x[idx] - c) / (d - c)) ** 2.
    idx = np.logical_and((c + d) / 2. <= x, x <= d)
    y[idx] = 2. * ((x[idx] - d) / (d - c)) ** 2.
    idx = x >= d
    y[idx] = 0
    return y


def smf(x, a, b):
    assert a <= b, 'a <= b is required.'
    y = np.ones(len(x))
    idx = x <= a
    y[idx] = 0
    idx = np.logical_and(a <= x, x <= (a + b) / 2.)
    y[idx] = 2. * ((x[idx] - a) / (b - a)) ** 2.
    idx = np.logical_and((a + b) / 2. <= x, x <= b)
    y[idx] = 1 - 2. * ((x[idx] - b) / (b - a)) ** 2.
    return y


def zmf(x, a, b):
    assert a <= b, 'a <= b is required.'
    y = np.ones(len(x))
    idx = np.logical_and(a <= x, x < (a + b) / 2.)
    y[idx] = 1 - 2. * ((x[idx] - a) / (b - a)) ** 2.
    idx = np.logical_and((a + b) / 2. <= x, x <= b)
    y[idx] = 2. * ((x[idx] - b) / (b - a)) ** 2.
    idx = x >= b
    y[idx] = 0
    return y


def piecemf(x, abc):
    a, b, c = abc
    assert a <= b and b <= c, '`abc` requires a <= b <= c.'
    y = np.zeros(len(x))
    idx = np.logical_and(a <= x, x <= b)
    y[idx] = (b * (x[idx] - a)) / float(c * (b - a))
    idx = np.logical_and(b < x, x <= c)
    y[idx] = x[idx] / float(c)
    idx = x >= c
    y[idx] = 1
    return y


#: the functions repeated here, by name (the test compares each with skfuzzy's)
FUNCTIONS = {f.__name__: f for f in (trimf, trapmf, gaussmf, gauss2mf, gbellmf, sigmf, dsigmf, psigmf, pimf,
                                      smf, zmf, piecemf)}
