"""Two-sample tests and calibration for comparing a few maps with many published logs
(Part A of REPRODUCTION.md) and a few maps of one size with a few of another (Part B). Standard library only, so that the report regenerates anywhere.

* `welch(a, b)`: Welch's unequal-variance t-test, two-sided.
* `mann_whitney(a, b)`: the Mann-Whitney U test, two-sided, exact (the rank-sum distribution
  enumerated, ties as mid-ranks), which is what samples of 3-10 against 6-20 call for.
* `percentile(value, sample)`: where a value falls among a sample (ties count half).
* `outside_chance(n)`: the chance that one more draw of the same process falls outside the range
  of n draws, 2/(n+1).
* `binomial_two_sided(k, n)`: the sign test of k of n misses leaning one way.
* `paired_t(differences)`: the paired t-test, for two measures of the same cases.
* `holm(pvalues)`: Holm's correction of a family of tests.
* `chi2_quantile(p, df)`: a quantile of the chi-square distribution, for the interval of a
  standard deviation estimated from few maps.
"""

import math
import statistics


def _incomplete_beta(a, b, x):
    """The regularised incomplete beta function I_x(a, b), by its continued fraction (Lentz)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    if x > (a + 1.0) / (a + b + 2.0):
        return 1.0 - _incomplete_beta(b, a, 1.0 - x)
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
                     + a * math.log(x) + b * math.log(1.0 - x)) / a
    tiny = 1e-300
    f, c, d = 1.0, 1.0, 0.0
    for i in range(400):
        m = i // 2
        if i == 0:
            numerator = 1.0
        elif i % 2 == 0:
            numerator = m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m))
        else:
            numerator = -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))
        d = 1.0 + numerator * d
        d = tiny if abs(d) < tiny else d
        d = 1.0 / d
        c = 1.0 + numerator / c
        c = tiny if abs(c) < tiny else c
        f *= c * d
        if abs(1.0 - c * d) < 1e-14:
            break
    return front * (f - 1.0)


def _lower_gamma(a, x):
    """The regularised lower incomplete gamma function P(a, x), by its power series (which
    converges for every x; the few degrees of freedom here keep it short)."""
    if x <= 0.0:
        return 0.0
    term = total = 1.0 / a
    n = 0
    while abs(term) > 1e-16 * abs(total):
        n += 1
        term *= x / (a + n)
        total += term
    return min(1.0, total * math.exp(a * math.log(x) - x - math.lgamma(a)))


def chi2_quantile(p, df):
    """The x at which the chi-square distribution with `df` degrees of freedom reaches p, by
    bisection of its distribution function P(df/2, x/2)."""
    low, high = 0.0, 1.0
    while _lower_gamma(df / 2, high / 2) < p:
        high *= 2
    for _ in range(200):
        mid = (low + high) / 2
        if _lower_gamma(df / 2, mid / 2) < p:
            low = mid
        else:
            high = mid
    return (low + high) / 2


def t_two_sided(t, df):
    """P(|T| >= |t|) for Student's t with df degrees of freedom."""
    return _incomplete_beta(df / 2.0, 0.5, df / (df + t * t))


def welch(a, b):
    """(t, degrees of freedom, two-sided p) of Welch's t-test of mean(a) = mean(b); p is None
    when a sample has fewer than 2 values or both have no spread."""
    if len(a) < 2 or len(b) < 2:
        return None, None, None
    va, vb = statistics.variance(a) / len(a), statistics.variance(b) / len(b)
    if va + vb == 0:
        return None, None, None
    t = (statistics.mean(a) - statistics.mean(b)) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return t, df, t_two_sided(t, df)


def _mid_ranks(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2.0 + 1.0
        i = j + 1
    return ranks


def mann_whitney(a, b):
    """(U of a, two-sided exact p) of the Mann-Whitney U test: the share of all ways to pick
    len(a) of the pooled mid-ranks whose rank sum is at least as far from its mean as a's."""
    if not a or not b:
        return None, None
    ranks = _mid_ranks(list(a) + list(b))
    # Doubled ranks are integers even with ties.
    doubled = [round(2 * r) for r in ranks]
    m = len(a)
    observed = sum(doubled[:m])
    # ways[k][s]: subsets of k ranks with doubled sum s.
    ways = [dict() for _ in range(m + 1)]
    ways[0][0] = 1
    for r in doubled:
        for k in range(m, 0, -1):
            for s, n in ways[k - 1].items():
                ways[k][s + r] = ways[k].get(s + r, 0) + n
    total = sum(ways[m].values())
    centre = m * (len(doubled) + 1)  # the mean doubled rank sum
    distance = abs(observed - centre)
    extreme = sum(n for s, n in ways[m].items() if abs(s - centre) >= distance - 1e-9)
    u = observed / 2.0 - m * (m + 1) / 2.0
    return u, min(1.0, extreme / total)


def percentile(value, sample):
    """Per cent of `sample` below `value`, ties counting half."""
    below = sum(v < value for v in sample) + 0.5 * sum(v == value for v in sample)
    return 100.0 * below / len(sample)


def outside_chance(n):
    """The chance that one more draw of the process that made n draws falls outside their range."""
    return 2.0 / (n + 1)


def binomial_two_sided(k, n):
    """Two-sided p of k or more extreme of n fair coin flips landing one way."""
    if n == 0:
        return 1.0
    k = max(k, n - k)
    tail = sum(math.comb(n, i) for i in range(k, n + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def paired_t(differences):
    """(t, degrees of freedom, two-sided p) of the paired t-test that the mean difference is 0;
    p is None with fewer than 2 differences or none that vary."""
    n = len(differences)
    if n < 2 or statistics.variance(differences) == 0:
        return None, None, None
    t = statistics.mean(differences) / math.sqrt(statistics.variance(differences) / n)
    return t, n - 1, t_two_sided(t, n - 1)


def holm(pvalues):
    """Holm's step-down adjustment of a family of p-values (None stays None)."""
    ranked = sorted((p, i) for i, p in enumerate(pvalues) if p is not None)
    adjusted, running = [None] * len(pvalues), 0.0
    for k, (p, i) in enumerate(ranked):
        running = max(running, min(1.0, (len(ranked) - k) * p))
        adjusted[i] = running
    return adjusted
