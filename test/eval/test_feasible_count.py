"""prompter-feasible: a set's infeasible episodes for each body, counted without running them."""
from prompter_eval import feasible_count


def test_counts_each_profile_and_refuses_an_unknown_one_in_one_line(capsys):
    assert feasible_count.main(["--scenes", "procedural", "--episodes", "2", "--profile", "alfred_agent",
                                "--profile", "tiago"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == "tiago: 0 of 2 infeasible for this body"          # rooms are built for TIAGo
    assert "alfred_agent: 0 of 2 infeasible for this body" in out
    assert feasible_count.main(["--episodes", "1", "--profile", "nosuch"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nosuch" in err[0]
