"""Counter-based Gaussian generator: statistics, reproducibility, layout independence, errors."""
import warnings

import numpy as np
import pytest
from scipy import stats

from spherectl.signals import standard_normal

N = 200_000


@pytest.fixture(scope="module")
def z():
    return standard_normal(12345, np.arange(N))


def test_shape_and_dtype(z):
    assert z.shape == (N, 3) and z.dtype == np.float64
    assert standard_normal(0, 5).shape == (3,)
    assert standard_normal(np.arange(4), 5, n=7).shape == (4, 7)
    assert standard_normal(np.arange(4)[:, None], np.arange(6)).shape == (4, 6, 3)
    assert np.all(np.isfinite(z))


def test_moments(z):
    se = 1 / np.sqrt(N)
    assert np.all(np.abs(z.mean(0)) < 5 * se)
    assert np.all(np.abs(z.var(0) - 1) < 5 * np.sqrt(2) * se)
    assert np.all(np.abs(stats.skew(z, axis=0)) < 5 * np.sqrt(6) * se)
    assert np.all(np.abs(stats.kurtosis(z, axis=0)) < 5 * np.sqrt(24) * se)


def test_no_correlation_between_samples_or_channels(z):
    lim = 5 / np.sqrt(N)
    for c in range(3):
        for lag in (1, 2, 3, 10):
            assert abs(np.corrcoef(z[lag:, c], z[:-lag, c])[0, 1]) < lim
    C = np.corrcoef(z.T)
    assert np.all(np.abs(C[np.triu_indices(3, 1)]) < lim)
    # neither between channels at adjacent indices
    assert abs(np.corrcoef(z[1:, 0], z[:-1, 1])[0, 1]) < lim


def test_ks_normality_along_k_and_across_seeds(z):
    for c in range(3):
        assert stats.kstest(z[:, c], "norm").pvalue > 1e-3
    zs = standard_normal(np.arange(N), 0)  # consecutive seeds, same index
    for c in range(3):
        assert stats.kstest(zs[:, c], "norm").pvalue > 1e-3
    assert abs(np.corrcoef(zs[1:, 0], zs[:-1, 0])[0, 1]) < 5 / np.sqrt(N)
    # seeds are not just shifted index streams: seed s at k+1 differs from seed s+1 at k
    a = standard_normal(np.arange(1000), 1)
    b = standard_normal(np.arange(1, 1001), 0)
    assert abs(np.corrcoef(a[:, 0], b[:, 0])[0, 1]) < 0.2


def test_value_depends_only_on_seed_index_and_channel():
    seeds = np.array([0, 7, 2**40, 2**64 - 1], dtype=np.uint64)
    k = np.arange(-50, 50)
    full = standard_normal(seeds[:, None], k)
    for i, s in enumerate(seeds):
        np.testing.assert_array_equal(full[i], standard_normal(int(s), k))
        # chunking the index range changes nothing
        chunks = np.concatenate([standard_normal(int(s), kk) for kk in np.array_split(k, 7)])
        np.testing.assert_array_equal(full[i], chunks)
        # scalar calls agree with the vectorised ones
        np.testing.assert_array_equal(full[i, 13], standard_normal(int(s), int(k[13])))
    # permuting the batch permutes the rows only
    perm = [2, 0, 3, 1]
    np.testing.assert_array_equal(standard_normal(seeds[perm][:, None], k), full[perm])
    # channel c does not depend on how many channels are asked for
    wide = standard_normal(7, k, n=5)
    np.testing.assert_array_equal(wide[:, :3], standard_normal(7, k))
    np.testing.assert_array_equal(standard_normal(7, k, n=1)[:, 0], wide[:, 0])


def test_reproducible_and_seed_sensitive():
    a = standard_normal(3, np.arange(100))
    np.testing.assert_array_equal(a, standard_normal(3, np.arange(100)))
    b = standard_normal(4, np.arange(100))
    assert not np.any(a == b)


def test_no_overflow_warnings_for_scalars_and_extremes():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        standard_normal(2**64 - 1, 2**62)
        standard_normal(0, -1)
        standard_normal(np.uint64(5), np.int64(9))
        standard_normal(np.int32(5), np.arange(3, dtype=np.int8))


@pytest.mark.parametrize(
    "seed,k,exc,match",
    [(1.5, 0, TypeError, "seed"), (True, 0, TypeError, "seed"), ("1", 0, TypeError, "seed"),
     (-1, 0, ValueError, "seed"), (np.array([1, -2]), 0, ValueError, "seed"), (None, 0, TypeError, "seed"),
     (1, 0.5, TypeError, "k"), (1, None, TypeError, "k"), (1, [0.0, 1.0], TypeError, "k")],
)
def test_bad_arguments(seed, k, exc, match):
    with pytest.raises(exc, match=match):
        standard_normal(seed, k)


@pytest.mark.parametrize("n", [0, -1, 2.0, True])
def test_bad_channel_count(n):
    with pytest.raises(ValueError, match="n must"):
        standard_normal(0, 0, n=n)
