import pytest

from vdm_estimator.core.ringbuffer import Push, RingBuffer


def test_in_order_and_wrap_around_keeps_newest() -> None:
    b: RingBuffer[int] = RingBuffer(4)
    for t in range(10):
        assert b.push(t * 10, t) is Push.OK
    assert len(b) == 4
    assert [t for t, _ in b] == [60, 70, 80, 90]
    assert b.oldest_t() == 60 and b.newest_t() == 90


def test_exact_time_lookup_and_latest_before() -> None:
    b: RingBuffer[str] = RingBuffer(8)
    for t in (100, 200, 300):
        b.push(t, f"s{t}")
    assert b.get(200) == "s200"
    assert b.get(201) is None
    assert b.latest_at_or_before(299) == (200, "s200")
    assert b.latest_at_or_before(300) == (300, "s300")
    assert b.latest_at_or_before(99) is None


def test_out_of_order_insert_sorted_across_wrap() -> None:
    b: RingBuffer[int] = RingBuffer(5)
    for t in (10, 20, 30, 40, 50, 60, 70):  # wrapped: 30..70
        b.push(t, t)
    assert b.push(65, 65) is Push.OUT_OF_ORDER  # full: drops 30
    assert [t for t, _ in b] == [40, 50, 60, 65, 70]
    assert [v for _, v in b] == [40, 50, 60, 65, 70]


def test_duplicate_and_too_old() -> None:
    b: RingBuffer[int] = RingBuffer(3)
    for t in (10, 20, 30):
        b.push(t, t)
    assert b.push(20, 99) is Push.DUPLICATE
    assert b.get(20) == 20
    assert b.push(5, 5) is Push.TOO_OLD
    assert len(b) == 3


def test_between_and_drop_older_than() -> None:
    b: RingBuffer[int] = RingBuffer(10)
    for t in range(0, 100, 10):
        b.push(t, t)
    assert [t for t, _ in b.between(25, 60)] == [30, 40, 50]
    assert b.drop_older_than(45) == 5
    assert b.oldest_t() == 50


def test_bad_capacity() -> None:
    with pytest.raises(ValueError, match="capacity"):
        RingBuffer(0)


def test_random_operations_match_a_sorted_list_model() -> None:
    # Given random pushes (in order, out of order, duplicates), drops and queries
    import random

    rng = random.Random(3)
    cap = 7
    b: RingBuffer[int] = RingBuffer(cap)
    model: list[int] = []  # sorted times, value == time
    for _ in range(3000):
        op = rng.random()
        t = rng.randrange(0, 400)
        if op < 0.6:
            res = b.push(t, t)
            if t in model:
                assert res is Push.DUPLICATE
            elif len(model) == cap and t < model[0]:
                assert res is Push.TOO_OLD
            else:
                if len(model) == cap:
                    model.pop(0)
                assert res is (Push.OK if not model or t > model[-1] else Push.OUT_OF_ORDER)
                model = sorted(model + [t])
        elif op < 0.7:
            assert b.drop_older_than(t) == sum(1 for m in model if m < t)
            model = [m for m in model if m >= t]
        # Then every query agrees with the model
        assert [x for x, _ in b] == model and [v for _, v in b] == model
        below = [m for m in model if m <= t]
        assert b.latest_at_or_before(t) == ((below[-1], below[-1]) if below else None)
        lo = rng.randrange(0, 400)
        assert [x for x, _ in b.between(lo, lo + 40)] == [m for m in model if lo <= m < lo + 40]
        assert b.get(t) == (t if t in model else None)
