"""Every evaluation command reads its episodes through one parser (prompter_eval/episode_args.py)."""
import argparse

import pytest

from prompter_eval import episode_args as EA
from prompter_sim_bridge.episodes import EpisodeError


def _parse(*argv, count=None):
    ap = argparse.ArgumentParser()
    EA.add_episode_args(ap, count)
    return ap.parse_args(list(argv))


def test_an_alfred_root_alone_means_alfred_s_valid_seen():
    a = _parse("--alfred-root", "/data/alfred")
    assert (EA.scenes(a), EA.split(a)) == ("alfred", "valid_seen")


def test_no_arguments_mean_the_embedded_procedural_rooms():
    a = _parse("--episodes", "3")
    assert (EA.scenes(a), EA.split(a)) == ("procedural", "rooms")
    # the task types take turns, so the first N cover N types
    assert EA.episode_ids(a) == ["procedural/room/pick_and_place_simple/0", "procedural/room/pick_two_obj_and_place/0",
                                 "procedural/room/look_at_obj_in_light/0"]


def test_an_ids_file_is_read_in_its_order_and_a_missing_one_is_an_oserror(tmp_path):
    ids = tmp_path / "ids.txt"
    ids.write_text("procedural/room/pick_and_place_simple/4\n\nprocedural/house/pick_and_place_simple/1\n")
    assert EA.episode_ids(_parse("--ids", str(ids))) == ["procedural/room/pick_and_place_simple/4",
                                                         "procedural/house/pick_and_place_simple/1"]
    with pytest.raises(OSError):
        EA.episode_ids(_parse("--ids", str(tmp_path / "none.txt")))


def test_an_unknown_set_is_an_episode_error():
    with pytest.raises(EpisodeError, match="unknown episode set"):
        EA.episode_ids(_parse("--split", "kitchens"))
