"""The convergence report says why the plastic work does not converge only where its runs show it: the
viscous and the plastic shares moving in opposite directions, each by more than their sum, and the plastic
share moving no less at the finest halving than at the one before."""

from verification.convergence.report import LOSS, PLASTIC, VISCOUS, _split_lines, richardson

DX_MM = [20.0, 10.0, 5.0, 2.5]


def table_of(viscous, plastic):
    loss = [v + p for v, p in zip(viscous, plastic)]
    return {name: (values, richardson(values)) for name, values in ((VISCOUS, viscous), (PLASTIC, plastic), (LOSS, loss))}


def test_a_trade_between_viscosity_and_plasticity_is_explained_with_its_changes():
    # the paper's Sec. 4 projectile, rounded: the sum settles near 0.52 while the split moves 3 points a halving
    lines = _split_lines(table_of([0.426, 0.417, 0.397, 0.353], [0.071, 0.102, 0.131, 0.162]), DX_MM)
    assert len(lines) == 1
    assert "why the plastic work does not converge" in lines[0]
    assert "+0.029 and +0.031" in lines[0] and "-0.020 and -0.044" in lines[0]


def test_a_plastic_share_that_settles_is_not_called_a_trade():
    # the same split, but the plastic share's change halves at each halving: it converges
    assert _split_lines(table_of([0.426, 0.41, 0.402, 0.398], [0.071, 0.087, 0.095, 0.099]), DX_MM) == []


def test_shares_that_move_together_change_the_loss_and_are_not_called_a_trade():
    # both rise: the total loss changes, nothing is traded
    assert _split_lines(table_of([0.30, 0.32, 0.34, 0.36], [0.05, 0.08, 0.11, 0.14]), DX_MM) == []


def test_an_elastic_setup_gets_no_bullet():
    table = table_of([0.4, 0.39, 0.38, 0.37], [0.0, 0.0, 0.0, 0.0])
    del table[LOSS], table[PLASTIC]
    assert _split_lines(table, DX_MM) == []
