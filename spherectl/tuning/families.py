"""Training and held-out scenario sets by reference family, over the design envelope's plant box.

Tuning for transfer: the gains are tuned on several *families* of reference
(:data:`TRAINING_FAMILIES`) with plants drawn over the whole uncertainty box
of :meth:`spherectl.Envelope.default` (inertias, viscous friction and the
centre-of-mass offset with gravity), with and without the paper's 40 % noise,
some runs starting off the reference; they are judged on families that
training never uses (:data:`HELDOUT_FAMILIES`), on plants at the corners of
the box (training draws from its inside), with other noise seeds and other
initial errors.

Training (:func:`family_training_sets`, 16 scenarios of 6 s, metrics from 2 s):

* ``circle``: shaft-tip circles 15 deg / 5 s, 25 deg / 3.5 s and 20 deg / 4 s;
* ``lissajous``: per-axis sines in ratio 3:2 (alpha : beta), 15-20 deg;
* ``step``: smoothed steps of 10-20 deg on every axis, in mixed directions;
* ``random-sines``: one sinusoid per axis with random amplitude (5-20 deg),
  frequency (0.08-0.3 Hz) and phase (seeded);

each family with plants drawn uniformly inside the box, half of them with
the 40 % noise (seeds ``1000..``), and half of all scenarios starting off the
reference on every axis (a quarter 10 deg off, a quarter 25 deg off; signs vary).

Held-out (:func:`family_heldout_sets`):

* ``figure-eight``: alpha : beta = 1 : 2 (the lemniscate-like shaft path), 20 deg / 5 s;
* ``spin-circle``: a 20 deg / 4.5 s circle while the rotor spins at 4 deg/s about its axis;
* ``nodding``: beta alone, 25 deg at 0.15 Hz;

each on the 8 corners of the box with full friction and the nominal plant, clean and with noise
(seeds ``9000..``), from the reference and from 8 deg and 20 deg off
(:data:`HELDOUT_OFFSETS_DEG`). :func:`check_disjoint` is the test's check that
held-out and training share no family, reference, plant or seed.
"""
from __future__ import annotations

import numpy as np

from ..controllers.envelope import Envelope
from ..motor import MotorParams
from .scenarios import EvalSet, _noise_power

__all__ = ["TRAINING_FAMILIES", "HELDOUT_FAMILIES", "HELDOUT_OFFSETS_DEG", "family_training_sets",
           "family_heldout_sets", "check_disjoint", "draw_plants", "transfer_plant", "transfer_sets"]

TRAINING_FAMILIES = ("circle", "lissajous", "step", "random-sines")
HELDOUT_FAMILIES = ("figure-eight", "spin-circle", "nodding")
#: Initial errors of the training scenarios by ``(k + j) % 4`` (deg, every axis): half start off the
#: reference, at 10 or 25 deg (the held-out sets start at 8 and 20 deg).
TRAIN_OFFSETS_DEG = (0.0, 10.0, 0.0, 25.0)
#: Initial errors of the held-out sets (deg, every axis, signs alternating).
HELDOUT_OFFSETS_DEG = (0.0, 8.0, 20.0)


def draw_plants(n, seed, envelope=None, *, inside=0.9):
    """``n`` plants drawn uniformly inside the envelope's box (each coordinate within ``inside`` of its
    half-range about the middle, so never on a corner), friction and centre-of-mass offset included."""
    env = Envelope.default() if envelope is None else envelope
    lo, hi = env.coefficient_box()
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    rng = np.random.default_rng(seed)
    nom = env.nominal
    out = []
    for _ in range(int(n)):
        u = rng.uniform(-inside, inside, size=lo.size)
        c = mid + u * half
        com = c[5] / (nom.mass * nom.g) if env.com_offset_max else 0.0
        out.append(nom.replace(Ia=c[0], Ip=c[1], friction=np.maximum(c[2:5], 0.0), com_offset=com))
    return tuple(out)


def _offset(mag, k):
    s = (1.0, -1.0, 1.0) if k % 2 == 0 else (-1.0, 1.0, -1.0)
    return tuple(mag * v for v in s)


def family_training_sets(*, T=6.0, t_start=2.0, seed=100, envelope=None):
    """The training sets by family (module docstring), ``{name: EvalSet}``, 16 scenarios in all.

    Examples
    --------
    >>> sets = family_training_sets()
    >>> sum(len(s) for s in sets.values()), sorted({s.family for s in sets.values()})
    (16, ['circle', 'lissajous', 'random-sines', 'step'])
    """
    power = _noise_power()
    rng = np.random.default_rng(seed)
    refs = {
        "circle": [("circle", 15.0, 5.0), ("circle", 25.0, 3.5), ("circle", 20.0, 4.0)],
        "lissajous": [("sine", (18.0, 15.0, 0.0), (0.2, 0.3, 0.0), (0.0, 0.0, 0.0)),
                      ("sine", (15.0, 20.0, 8.0), (0.15, 0.1, 0.1), (0.5, 0.0, 0.0))],
        "step": [("step", (15.0, -10.0, 12.0), 1.0, 0.9), ("step", (-20.0, 15.0, -10.0), 0.5, 0.8)],
        "random-sines": [("sine", tuple(np.round(rng.uniform(5.0, 20.0, 3), 2)),
                          tuple(np.round(rng.uniform(0.08, 0.3, 3), 3)),
                          tuple(np.round(rng.uniform(0.0, 2 * np.pi, 3), 3))) for _ in range(2)],
    }
    plan = []
    for fam, rs in refs.items():
        for i, r in enumerate(rs):
            plan.append((fam, i, r))
    sets = {}
    seed_no = 1000
    k = 0
    counts = {("circle", 0): 2, ("circle", 1): 1, ("circle", 2): 1, ("lissajous", 0): 2, ("lissajous", 1): 2,
              ("step", 0): 2, ("step", 1): 2, ("random-sines", 0): 2, ("random-sines", 1): 2}
    for fam, i, r in plan:
        n = counts[(fam, i)]
        plants = draw_plants(n, seed + 17 * k + 1, envelope)
        for j in range(n):
            noisy = (k + j) % 2 == 0
            off = _offset(TRAIN_OFFSETS_DEG[(k + j) % 4], k)
            name = f"train-{fam}-{i}-{j}"
            sets[name] = EvalSet(name, r, (plants[j],), (seed_no,), power if noisy else None, T=T,
                                     t_start=t_start, initial_offset_deg=off, family=fam)
            seed_no += 1
        k += 1
    return sets


def family_heldout_sets(*, T=7.0, t_start=2.0, offsets_deg=HELDOUT_OFFSETS_DEG, noise=(False, True),
                        corners=True, envelope=None, families=HELDOUT_FAMILIES):
    """The held-out sets by family (module docstring), ``{name: EvalSet}``.

    One set per family, noise setting and initial offset; each holds the
    nominal plant and (``corners``) the 8 corners of the envelope's box with
    full friction (inertias, centre-of-mass offset at their extremes).

    Examples
    --------
    >>> held = family_heldout_sets(offsets_deg=(0.0,), noise=(False,))
    >>> sorted(held), len(held["figure-eight-clean-0deg"])
    (['figure-eight-clean-0deg', 'nodding-clean-0deg', 'spin-circle-clean-0deg'], 9)
    """
    env = Envelope.default() if envelope is None else envelope
    power = _noise_power()
    refs = {"figure-eight": ("sine", (20.0, 20.0, 0.0), (0.2, 0.4, 0.0), (0.0, 0.0, 0.0)),
            "spin-circle": ("circle", 20.0, 4.5, 4.0),
            "nodding": ("sine", (0.0, 25.0, 0.0), (0.0, 0.15, 0.0), (0.0, 0.0, 0.0))}
    fmax = env.friction_max
    hard = tuple(c for c in env.corners() if np.array_equal(c.friction, fmax))  # the 8 corners with full friction
    plants = (env.nominal,) + (hard if corners else ())
    out = {}
    seed_no = 9000
    for fam in families:
        for noisy in noise:
            for m, mag in enumerate(offsets_deg):
                name = f"{fam}-{'noisy' if noisy else 'clean'}-{mag:g}deg"
                seeds = tuple(range(seed_no, seed_no + len(plants)))
                seed_no += len(plants)
                out[name] = EvalSet(name, refs[fam], plants, seeds, power if noisy else None, T=T,
                                        t_start=t_start, initial_offset_deg=_offset(mag, m), family=fam)
    return out


#: The issue's transfer check: a plant and paths never used in design or training.
def transfer_plant(nominal=None):
    """The transfer-check plant: ``Ia`` +25 %, ``Ip`` -20 % (opposite directions), the centre of mass 0.1 mm
    off the centre (gravity acts), viscous friction 2e-4 N m s/rad on every axis."""
    nom = MotorParams.default() if nominal is None else nominal
    return nom.replace(Ia=1.25 * nom.Ia, Ip=0.8 * nom.Ip, com_offset=1e-4, friction=2e-4)


def transfer_sets(*, T=8.0, t_start=3.0):
    """The transfer check (README): a figure-eight (25 deg, 6 s) and a wider, faster circle (30 deg, 3 s) on
    :func:`transfer_plant`, clean and with the 40 % noise, from rest on the reference's start and from 8 and
    20 deg off (at rest), ``{name: EvalSet}`` (one scenario each; noise seed 12345)."""
    power = _noise_power()
    refs = {"figure-eight-25deg-6s": ("sine", (25.0, 25.0, 0.0), (1 / 6, 1 / 3, 0.0), (0.0, 0.0, 0.0)),
            "circle-30deg-3s": ("circle", 30.0, 3.0)}
    p = transfer_plant()
    out = {}
    for rname, ref in refs.items():
        for noisy in (False, True):
            for k, mag in enumerate((0.0, 8.0, 20.0)):
                name = f"transfer-{rname}-{'noisy' if noisy else 'clean'}-rest{'' if not mag else f'-{mag:g}deg'}"
                out[name] = EvalSet(name, ref, (p,), (12345,), power if noisy else None, T=T, t_start=t_start,
                                        initial_offset_deg=_offset(mag, k), from_rest=True, family="transfer")
    return out


def check_disjoint(train, held):
    """Raise ValueError if held-out and training sets share a family, a reference, a plant or a seed."""
    tf = {s.family for s in train.values()}
    hf = {s.family for s in held.values()}
    if tf & hf:
        raise ValueError(f"families {sorted(tf & hf)} are both in training and held out")
    tr = {repr(s.reference) for s in train.values()}
    hr = {repr(s.reference) for s in held.values()}
    if tr & hr:
        raise ValueError(f"references {sorted(tr & hr)} are both in training and held out")
    key = lambda p: (p.Ia, p.Ip, tuple(p.friction), p.com_offset)  # noqa: E731
    tp = {key(p) for s in train.values() for p in s.params}
    hp = {key(p) for s in held.values() for p in s.params}
    if tp & hp:
        raise ValueError(f"{len(tp & hp)} plants are both in training and held out")
    ts = {v for s in train.values() for v in s.seeds}
    hs = {v for s in held.values() for v in s.seeds}
    if ts & hs:
        raise ValueError(f"seeds {sorted(ts & hs)[:5]} are both in training and held out")
    return True
