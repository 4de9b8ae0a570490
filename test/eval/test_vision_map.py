"""prompter-vision-map: the look-around maps from the simulator's depth and the network's."""
from prompter_eval.vision_map import main


def test_the_picture_compares_the_maps_and_the_learned_options_free_floor(tmp_path, capsys):
    out = tmp_path / "m.png"
    assert main(["--episode", "procedural/room/pick_and_place_simple/0", "--floor-height", "0.05", "0.25",
                 "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    free = {line.split(":")[0]: float(line.split("free floor ")[1].split()[0])
            for line in lines if "free floor" in line}
    assert list(free) == ["simulator depth", "learned depth, floor below 0.05 m", "learned depth, floor below 0.25 m",
                          "learned depth, as vision=learned maps it"]
    assert free["learned depth, floor below 0.25 m"] > free["learned depth, floor below 0.05 m"]
    # floor clearing and near obstacles free more of it again (procedural room: 3.9 -> 7.8 m²)
    assert free["learned depth, as vision=learned maps it"] > free["learned depth, floor below 0.25 m"]
    assert free["simulator depth"] > 0 and out.stat().st_size > 10_000


def test_an_unknown_episode_is_named(capsys):
    assert main(["--episode", "procedural/room/no_such_task/0"]) == 2
    assert "prompter-vision-map: unknown episode" in capsys.readouterr().err
