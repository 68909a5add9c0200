"""Pairing colour images with their depth frames (util/depth_pairing.py), without ROS."""

from tiago_routine.util.depth_pairing import DepthFrames, Pairing


def test_an_image_gets_the_depth_frame_of_its_stamp_whichever_came_first():
    frames = DepthFrames(kept=4, down_after=2.0)
    frames.listen_from(10.0)
    assert frames.pair(10.1) == (Pairing.WAIT, None)  # the colour image came first
    frames.add(10.1, "d1")
    frames.add(10.2, "d2")
    assert frames.pair(10.1) == (Pairing.FOUND, "d1")
    assert frames.pair(10.2) == (Pairing.FOUND, "d2")


def test_an_image_behind_the_depth_stream_is_missed_not_waited_for():
    frames = DepthFrames(kept=4, down_after=2.0)
    frames.listen_from(0.0)
    for i in range(1, 11):
        frames.add(i / 10, f"d{i}")
    assert frames.pair(0.3) == (Pairing.MISSED, None)  # evicted: only the latest 4 are kept
    assert frames.pair(0.75) == (Pairing.MISSED, None)  # never rendered
    assert frames.pair(0.7) == (Pairing.FOUND, "d7")


def test_only_a_depth_stream_that_is_down_lets_an_image_stand_alone():
    frames = DepthFrames(kept=4, down_after=2.0)
    frames.listen_from(5.0)
    assert frames.pair(6.9)[0] is Pairing.WAIT  # the first depth frame may still come
    assert frames.pair(7.1)[0] is Pairing.DOWN
    frames.add(7.2, "d")
    assert frames.pair(7.3)[0] is Pairing.WAIT
    assert frames.pair(9.3)[0] is Pairing.DOWN  # nothing since 7.2


def test_a_new_subscription_forgets_the_old_frames():
    frames = DepthFrames(kept=4, down_after=2.0)
    frames.listen_from(0.0)
    frames.add(1.0, "old")
    frames.listen_from(50.0)  # e.g. the simulator restarted, or the stream was idle
    assert frames.pair(1.0)[0] is not Pairing.FOUND
    assert frames.pair(50.5)[0] is Pairing.WAIT
