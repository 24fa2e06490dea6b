"""temper's seeded stream and seeds, against values the Rust crates give."""

import pytest

import temper


def test_the_stream_draws_what_the_rust_learners_draw():
    # Golden values of temper-policy-rng's stream of seed 7 (ChaCha8), drawn in Rust with
    # rand 0.10 in this order: random::<f64>(), random_range(0..3), random::<f64>(),
    # random_range(0..1000). Exact.
    r = temper.PolicyRng(7)
    assert (r.seed, r.word_pos) == (7, 0)
    assert r.random() == 0.15779609702061936
    assert r.below(3) == 0
    assert r.random() == 0.2700894589461361
    assert r.below(1000) == 704
    assert r.word_pos == 6
    # Another stream of the same seed starts over.
    assert temper.PolicyRng(7).random() == 0.15779609702061936


def test_bad_arguments_are_refused_by_name():
    with pytest.raises(ValueError, match=r"below\(n\) needs n >= 1"):
        temper.PolicyRng(1).below(0)
    with pytest.raises(ValueError, match='phase "test" is not "train" or "greedy"'):
        temper.coin_episode_seed(1, "test", 0)
    with pytest.raises(OverflowError):
        temper.PolicyRng(-1)


def test_table_v_is_the_papers():
    assert temper.TABLE_V == {
        "episodes": 500,
        "epochs": 50,
        "alpha": 0.3,
        "gamma": 0.7,
        "epsilon": 0.3,
    }
    assert temper.PROTOCOL_VERSION == 6
