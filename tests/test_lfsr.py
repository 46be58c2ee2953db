import pytest

from model.lfsr import MASK, Lfsr, seed_state


def bit_serial(state, n):
    """The recurrence s[n] = s[n-31] ^ s[n-28], one bit at a time; the register's bit i is
    s[n-1-i]."""
    hist = [(state >> i) & 1 for i in range(31)][::-1]  # oldest first
    out = []
    for _ in range(n):
        b = hist[-31] ^ hist[-28]
        hist.append(b)
        out.append(b)
    return out


@pytest.mark.parametrize("seed", [1, 0x7FFFFFFF, 0x12345678, seed_state(0)])
@pytest.mark.parametrize("k", [1, 5, 8, 28])
def test_draws_follow_the_bit_serial_recurrence(seed, k):
    lfsr = Lfsr(seed)
    words = [lfsr.draw(k) for _ in range(40)]
    bits = bit_serial(seed, 40 * k)
    expect = [int("".join(map(str, bits[i * k:(i + 1) * k])), 2) for i in range(40)]
    assert words == expect


def test_state_is_the_last_31_bits():
    lfsr = Lfsr(0x1234567)
    lfsr.draw(8)
    bits = bit_serial(0x1234567, 8)
    assert lfsr.state & 0xFF == int("".join(map(str, bits)), 2)
    assert lfsr.state >> 8 == 0x1234567 & (MASK >> 8)


def test_seed_state_is_nonzero_31_bit_and_spread():
    states = {seed_state(s) for s in range(1000)}
    assert len(states) == 1000
    assert all(0 < s <= MASK for s in states)
    with pytest.raises(ValueError, match="nonzero"):
        Lfsr(0)
    with pytest.raises(ValueError, match="1 to 28 bits"):
        Lfsr(1).draw(29)


def test_bits_are_balanced():
    lfsr = Lfsr(seed_state(5))
    ones = sum(bin(lfsr.draw(8)).count("1") for _ in range(10000))
    assert 39000 < ones < 41000
