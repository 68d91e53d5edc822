"""core.numbers.beside: a number printed beside a limit reads on the side of it the number is on (the stability
warnings' "stability number 0.5004 > 0.5", the assessment report's "OVER 1.004 x")."""

from vphri_mj.core.numbers import beside


def test_a_number_just_over_its_limit_gets_the_digits_that_show_it_over():
    assert beside(0.5004, 0.5) == "0.5004"  # "0.50" would read as the limit itself
    assert beside(1.004, 1.0) == "1.004" and beside(1.0000004, 1.0) == "1.0000004"
    assert beside(0.73, 0.5) == "0.73"  # well over: the usual two decimals
    for value in (1.004, 1.0005, 1.00000001, 0.5 + 1e-9):
        limit = 1.0 if value > 1 else 0.5
        assert float(beside(value, limit)) > limit


def test_a_number_at_or_below_its_limit_never_reads_over_it():
    assert beside(1.0, 1.0) == "1.00"  # at the limit: as the limit
    assert beside(0.9996, 1.0) == "1.00"  # below, rounded to the limit: not over it
    assert beside(0.49994, 0.49995) == "0.4999"  # "0.50" would read over the limit it is under
    assert beside(0.62, 1.0) == "0.62"
    assert float(beside(0.999999999, 1.0)) <= 1.0


def test_the_digits_stop_at_the_cap_and_give_the_full_repr_beyond():
    assert beside(1 + 1e-12, 1.0, most=6) == repr(1 + 1e-12)
    assert beside(1 + 1e-9, 1.0, most=6) == repr(1 + 1e-9)
    assert beside(1 + 1e-9, 1.0) == "1.000000001"  # the default cap (12) reaches it
    assert beside(1.0004, 1.0, digits=4, most=4) == "1.0004"  # digits and cap both 4: one try
    assert beside(1.00004, 1.0, digits=4, most=4) == repr(1.00004)
