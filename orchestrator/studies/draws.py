"""The Monte Carlo's variates for many samples at once, exactly as numpy draws them one by one.

Sample i's variate of dispersion d is the first draw of
default_rng(SeedSequence(seed, spawn_key=(i, position of d))): U(-1, 1) or N(0, 1)
(orchestrator.studies.sampling). Making one SeedSequence and one Generator per
variate costs ~24 us; a Monte Carlo of 1,000 samples of 14 dispersions spent a
third of a second on it. Here numpy's own algorithms run on arrays:
SeedSequence's entropy pool (hashmix and mix, 32-bit words) and generate_state
for every (i, d) at once; PCG64's seeding (two 128-bit LCG steps) and its first
output (XSL-RR) in Python integers; a uniform is -1 + 2 (x >> 11) 2^-53 as
Generator.uniform computes it; a normal is drawn by one reused Generator whose
PCG64 state is set to the seeded one. The numbers are numpy's to the last bit
(tests/studies/test_draws.py compares them with default_rng over seeds, indices
and positions); an entropy word that does not fit 32 bits is left to numpy.
"""

import numpy as np

INIT_A, MULT_A, INIT_B, MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
MIX_MULT_L, MIX_MULT_R = 0xCA01F9DD, 0x4973F715
POOL_SIZE = 4
PCG64_MULTIPLIER = (2549297995355413924 << 64) | 4865540595714422341
MASK128, MASK64 = (1 << 128) - 1, (1 << 64) - 1
WORD = 2**32


class _HashConstant:
    """SeedSequence's running hash constant (the same sequence for every entropy)."""

    def __init__(self, value: int, multiplier: int):
        self.value, self.multiplier = np.uint32(value), np.uint32(multiplier)

    def mix_in(self, value: np.ndarray) -> np.ndarray:
        value = value ^ self.value
        self.value = np.uint32((int(self.value) * int(self.multiplier)) % WORD)
        value = value * self.value
        return value ^ (value >> np.uint32(16))


def _mix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    result = np.subtract(np.multiply(np.uint32(MIX_MULT_L), x), np.multiply(np.uint32(MIX_MULT_R), y),
                         dtype=np.uint32)
    return np.bitwise_xor(result, np.right_shift(result, np.uint32(16)))


def seeded_states(seed: int, indices: np.ndarray, positions: np.ndarray) -> list[tuple[int, int]]:
    """(state, inc) of PCG64(SeedSequence(seed, spawn_key=(index, position))) per pair: seed,
    indices and positions each below 2^32."""
    indices = np.asarray(indices, dtype=np.uint32)
    zero = np.zeros_like(indices)
    entropy = [zero + np.uint32(seed), zero, zero, zero, indices, np.asarray(positions, dtype=np.uint32) + zero]
    hash_a = _HashConstant(INIT_A, MULT_A)
    pool = [hash_a.mix_in(entropy[i]) for i in range(POOL_SIZE)]
    for source in range(POOL_SIZE):
        for target in range(POOL_SIZE):
            if source != target:
                pool[target] = _mix(pool[target], hash_a.mix_in(pool[source]))
    for source in range(POOL_SIZE, len(entropy)):
        for target in range(POOL_SIZE):
            pool[target] = _mix(pool[target], hash_a.mix_in(entropy[source]))
    hash_b = _HashConstant(INIT_B, MULT_B)
    words = [hash_b.mix_in(pool[i % POOL_SIZE]).astype(np.uint64) for i in range(8)]
    halves = [(words[2 * k] | (words[2 * k + 1] << np.uint64(32))).tolist() for k in range(4)]
    states = []
    for high, low, seq_high, seq_low in zip(*halves, strict=True):
        inc = ((((seq_high << 64) | seq_low) << 1) | 1) & MASK128
        state = (inc + ((high << 64) | low)) & MASK128        # step from 0, add initstate
        states.append(((state * PCG64_MULTIPLIER + inc) & MASK128, inc))
    return states


def first_uint64(state: int, inc: int) -> int:
    """PCG64's first output from a seeded state: one LCG step, then XSL-RR."""
    state = (state * PCG64_MULTIPLIER + inc) & MASK128
    folded, rotation = ((state >> 64) ^ state) & MASK64, state >> 122
    return ((folded >> rotation) | (folded << ((64 - rotation) & 63))) & MASK64


def first_draws(seed: int, indices, positions, normal) -> np.ndarray:
    """(len(indices), len(positions)): the first U(-1, 1) (normal False) or N(0, 1) draw of
    default_rng(SeedSequence(seed, spawn_key=(i, p))) for every index i and position p."""
    indices, positions = np.asarray(indices, dtype=np.int64), np.asarray(positions, dtype=np.int64)
    normal = np.asarray(normal, dtype=bool)
    out = np.empty((len(indices), len(positions)))
    if out.size == 0:
        return out
    if max(seed, int(indices.max()), int(positions.max())) >= WORD or min(seed, int(indices.min())) < 0:
        for row, i in enumerate(indices.tolist()):
            for column, (p, is_normal) in enumerate(zip(positions.tolist(), normal.tolist(), strict=True)):
                rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i, p)))
                out[row, column] = rng.standard_normal() if is_normal else rng.uniform(-1.0, 1.0)
        return out
    pair_index = np.repeat(indices, len(positions))
    pair_position = np.tile(positions, len(indices))
    bit_generator = np.random.PCG64(0)
    generator = np.random.Generator(bit_generator)
    flat = out.reshape(-1)
    normals = np.tile(normal, len(indices)).tolist()
    for k, ((state, inc), is_normal) in enumerate(zip(seeded_states(seed, pair_index, pair_position), normals,
                                                    strict=True)):
        if is_normal:
            bit_generator.state = {"bit_generator": "PCG64", "state": {"state": state, "inc": inc},
                                   "has_uint32": 0, "uinteger": 0}
            flat[k] = generator.standard_normal()
        else:
            flat[k] = -1.0 + 2.0 * ((first_uint64(state, inc) >> 11) * (1.0 / 9007199254740992.0))
    return out
