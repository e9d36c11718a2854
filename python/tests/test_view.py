"""The viewer from Python: `view`, `DexterityMap.show`, `Plan.show`, `Trajectory.show`.
The oracle is `dexspace view` on the same map and plan (the CLI's page, byte for byte)
and Python's own HTML parser for the iframe's escaping."""

import html

import numpy as np
import pytest

import dexspace as ds
import pages
from conftest import COARSE_GOAL, COARSE_START, run_cli


@pytest.fixture(scope="module")
def coarse_plan(coarse_map):
    p = ds.plan(coarse_map, COARSE_START, COARSE_GOAL)
    assert p is not None
    return p


def test_view_of_map_and_plan_is_the_page_of_dexspace_view(coarse_map, coarse_plan, coarse_cli, tmp_path):
    page = tmp_path / "map_plan.html"
    r = run_cli("view", "--map", coarse_cli["map"], "--plan", coarse_cli["plan"], "--out", str(page))
    assert r.returncode == 0, r.stderr
    cli = page.read_text(encoding="utf-8")
    # A dict names the plans, as the CLI names them by file stem (`plan.csv`).
    v = ds.view(coarse_map, plans={"plan": coarse_plan})
    assert v.html == cli
    assert v.title == "paper-7r, joint 6 locked at 149°"
    saved = tmp_path / "saved.html"
    v.save(saved)
    assert saved.read_text(encoding="utf-8") == cli
    v.save(saved)  # over the file already there, as numpy.save does


def test_show_draws_what_its_object_holds(coarse_map, coarse_plan, failed):
    t = ds.follow(failed, coarse_map, coarse_plan)
    assert t is not None
    m_page = pages.payload(coarse_map.show().html)
    assert m_page["plans"] == [] and m_page["trajectory"] is None
    assert m_page["cubes"]["count"] == len(coarse_map)
    p_page = pages.payload(coarse_plan.show().html)
    assert [q["points"] for q in p_page["plans"]] == [coarse_plan.path.tolist()]
    assert p_page["trajectory"] is None
    t_page = pages.payload(t.show().html)
    assert t_page["plans"] == [] and t_page["trajectory"]["samples"] == len(t)
    both = pages.payload(ds.view(coarse_map, plans=[coarse_plan, coarse_plan.path], trajectory=t).html)
    assert [q["name"] for q in both["plans"]] == ["plan 1", "plan 2"]
    assert both["trajectory"] == t_page["trajectory"]
    # The arm's points: the healthy arm's joint-frame origins; the last is the tool,
    # which FK of the trajectory's full joint vectors puts at its positions.
    n = t_page["trajectory"]["points_per_sample"]
    points = pages.floats(t_page["trajectory"]["points"]).reshape(len(t), n, 3)
    np.testing.assert_allclose(points[:, -1, :], t.positions, atol=1e-5)


def test_repr_html_is_the_page_in_an_iframe_srcdoc(coarse_map):
    # A title with every character the attribute must escape.
    title = 'a "quoted" <b>title</b> & \'more\' &amp; </iframe>'
    v = ds.view(coarse_map, title=title)
    out = v._repr_html_()
    assert out.startswith("<iframe ") and out.endswith("</iframe>") and out.count("<iframe") == 1
    frames = pages.iframes(out)
    assert len(frames) == 1
    assert frames[0]["srcdoc"] == v.html
    assert frames[0]["title"] == "dexspace viewer: " + title
    assert "height: 600px" in frames[0]["style"]
    # The page's own <title> escapes the text for HTML.
    assert pages.title(v.html) == "dexspace viewer: " + html.escape(title, quote=True).replace("&#x27;", "'")


def test_view_refuses_what_it_cannot_draw(coarse_map, coarse_plan, arm):
    with pytest.raises(ValueError, match=r"view: plans: expected a list of plans"):
        ds.view(coarse_map, plans=coarse_plan)
    with pytest.raises(ValueError, match=r"view: plans\[0\]: expected a Plan or points \(P, 3\) in m, got shape \[2\]"):
        ds.view(coarse_map, plans=[[1.0, 2.0]])
    with pytest.raises(ValueError, match=r"view: plans\[0\].*finite"):
        ds.view(coarse_map, plans=[np.array([[0.0, 0.0, np.nan]])])
    # A trajectory of another arm (joint 4 locked) over the joint-6 map.
    other_arm = arm.lock({4: np.radians(75)})
    other = ds.DexterityMap.build(other_arm, voxel=4.0, attitudes="uniform:4", samples=2_000, seed=1)
    path = np.array([other.centres[np.argmax(other.dexterity)]])
    t = ds.follow(other_arm, other, path)
    assert t is not None
    with pytest.raises(ValueError, match=r"view: trajectory: of paper-7r \(joint 4 locked at 75°\), not of the map's arm \(paper-7r, joint 6 locked at 149°\)"):
        ds.view(coarse_map, trajectory=t)
    with pytest.raises(FileNotFoundError):
        coarse_map.show().save("/nonexistent-dir/view.html")


def test_view_draws_a_scene_as_dexspace_view_does(coarse_map, coarse_cli, tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text('[[obstacles]]\nname = "pillar"\nkind = "cylinder"\nradius = 0.5\nlength = 4\nxyz = [2, 0, 1]\nmargin = 0.1\n')
    page = tmp_path / "scene.html"
    r = run_cli("view", "--map", coarse_cli["map"], "--scene", str(scene), "--floor", "-3", "--out", str(page))
    assert r.returncode == 0, r.stderr
    v = ds.view(coarse_map, scene=str(scene), floor=-3.0)
    assert v.html == page.read_text(encoding="utf-8")
    obstacles = pages.payload(v.html)["collision"]["obstacles"]
    assert [(o["name"], o["kind"]) for o in obstacles] == [("pillar", "cylinder"), ("floor", "half-space")]
    assert obstacles[0]["xyz"] == [2.0, 0.0, 1.0] and obstacles[0]["margin"] == 0.1
    assert "collision" not in pages.payload(ds.view(coarse_map).html)
    bad = tmp_path / "bad.toml"
    bad.write_text('[[obstacles]]\nkind = "cone"\n')
    with pytest.raises(ValueError, match=r"view: .*bad.toml: field `obstacles\[1\].kind`: unknown kind `cone`"):
        ds.view(coarse_map, scene=str(bad))
