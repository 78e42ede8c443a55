"""Bad input must not hang, crash or mislead (a fuzz over kinds of bad input).

Given one kind of bad input (a broken scene file, a bad value, a bad override, a bad
option, an output that cannot be written, a set-up the machine cannot hold), when psph
is started on it, then it exits with status 2 within 30 s, printing exactly one line
``psph: error: ...`` that names the problem, with no traceback and no output left
behind: as a process on its own; in process on every rank under ``mpirun -n 2`` (the
``mpi`` tests); and as ``mpirun -n 2`` and ``-n 3`` jobs for a sample of the kinds.
Every numeric key of every case is also checked with NaN and infinity.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import subprocess
import sys
import time
import typing
from pathlib import Path

import pytest

from psph.studies.launch import mpi_env

ROOT = Path(__file__).resolve().parent.parent
ENV = mpi_env()  # a child started from an MPI test is not itself an MPI rank
LIMIT_S = 30.0
SHEET = 'schema_version = 1\ncase = "sheet"\n[domain]\ndx = 5e-6\nlx = 20e-6\nly = 20e-6\nlz = 20e-6\n'



def _stl(triangles) -> str:
    """An ASCII STL of ``triangles`` (corner coordinates, mm)."""
    facets = "".join("facet normal 0 0 0\nouter loop\n" + "".join(
        f"vertex {x} {y} {z}\n" for x, y, z in t) + "endloop\nendfacet\n" for t in triangles)
    return f"solid part\n{facets}endsolid part\n"


def _cube(lo=(0.0, 0.0, 0.0), side=0.1):
    """The 12 outward triangles of a cube (mm)."""
    v = [(lo[0] + side * x, lo[1] + side * y, lo[2] + side * z)
         for z in (0, 1) for y in (0, 1) for x in (0, 1)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return [[v[i] for i in t] for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]


CUBE = _cube()
MESH = ('schema_version = 1\ncase = "sheet"\n[numerics]\nwalls = "one_sided"\n'
        'volumes = "full"\n[domain]\ndx = 10e-6\nunits = "mm"\n')

# files written into the test's directory, by name
FILES = {
    "cube.stl": _stl(CUBE),
    "open.stl": _stl(CUBE[:-1]),
    "mixed.stl": _stl(CUBE[:-1] + [CUBE[-1][::-1]]),
    "fins.stl": _stl(CUBE + _cube((0.1, 0.1, 0.0))),  # two cubes sharing one edge
    "garbage.stl": "this is not a mesh\n",
    "part.xyz": "0 0 0\n",
    "mesh.toml": MESH + 'mesh = "cube.stl"\n',
    "meshnounits.toml": MESH.replace('units = "mm"\n', "") + 'mesh = "cube.stl"\n',
    "meshboxsize.toml": MESH + 'mesh = "cube.stl"\nlx = 50e-6\n',
    "meshmirror.toml": MESH.replace('walls = "one_sided"\nvolumes = "full"\n', "")
    + 'mesh = "cube.stl"\n',
    "meshbeam.toml": MESH + 'mesh = "cube.stl"\n[effects.laser]\noffset_x = 80e-6\n',
    "partsdifference.toml": MESH.replace('units = "mm"\n', "")
    + '[[domain.parts]]\nshape = "box"\noperation = "difference"\nlo = [0, 0, 0]\n'
      'hi = [1e-4, 1e-4, 1e-4]\n',
    "thinplate.toml": MESH.replace('units = "mm"\n', "")
    + '[[domain.parts]]\nshape = "box"\nlo = [0, 0, 0]\nhi = [2e-4, 2e-4, 4e-5]\n',
    "empty.toml": "",
    "nocase.toml": "schema_version = 1\n[domain]\ndx = 5e-6\n",
    "badcase.toml": 'schema_version = 1\ncase = "shet"\n',
    "intcase.toml": "schema_version = 1\ncase = 5\n",
    "noversion.toml": 'case = "sheet"\n[domain]\ndx = 5e-6\n',
    "version2.toml": 'schema_version = 2\ncase = "sheet"\n',
    "malformed.toml": 'schema_version = 1\ncase = "sheet"\n[domain\ndx = 5e-6\n',
    "binary.toml": b"\xff\xfe\x00garbage\x9c",
    "valuesection.toml": 'schema_version = 1\ncase = "sheet"\nnumerics = 5\n',
    "topkey.toml": SHEET + "[output]\nfoo = 1\n",
    "toplevel.toml": 'schema_version = 1\ncase = "sheet"\nfoo = 1\n[domain]\ndx = 5e-6\n',
    "nodomain.toml": 'schema_version = 1\ncase = "sheet"\n[time]\nend = 1e-6\n',
    "nodx.toml": 'schema_version = 1\ncase = "sheet"\n[domain]\nlx = 20e-6\n',
    "effectvalue.toml": SHEET + "[effects]\nlaser = 3\n",
    "sheet.toml": SHEET,
}

# (id, arguments, what the message must say); {tmp} is the test's directory
CASES = [
    # the scene file's structure
    ("empty file", ["{tmp}/empty.toml"], "the scene is empty"),
    ("no case", ["{tmp}/nocase.toml"], "missing required key case; choose one of"),
    ("unknown case", ["{tmp}/badcase.toml"], "case = 'shet' is not a known case (did you mean 'sheet'?)"),
    ("case not a string", ["{tmp}/intcase.toml"], "case = 5 is not a known case"),
    ("no schema_version", ["{tmp}/noversion.toml"], "missing required key schema_version"),
    ("bad schema_version", ["{tmp}/version2.toml"], "schema_version = 2 is not supported"),
    ("a directory as the scene", ["{tmp}"], "is a directory, not a scene file"),
    ("no such scene", ["lazer_27k"], "no scene file or built-in scene 'lazer_27k' (did you mean 'laser_27k'?)"),
    ("malformed TOML", ["{tmp}/malformed.toml"], "not valid TOML"),
    ("not UTF-8", ["{tmp}/binary.toml"], "not valid TOML"),
    ("a section that is a value", ["{tmp}/valuesection.toml"], "numerics must be a table"),
    ("unknown key in a file", ["{tmp}/topkey.toml"], "unknown key output.foo"),
    ("unknown top-level key", ["{tmp}/toplevel.toml"], "unknown key foo; sections of case 'sheet'"),
    ("required section missing", ["{tmp}/nodomain.toml"], "missing required section [domain]"),
    ("required key missing", ["{tmp}/nodx.toml"], "missing required key domain.dx (a float)"),
    ("an effect that is a value", ["{tmp}/effectvalue.toml"], "effects.laser must be a table"),
    # unknown keys at every level
    ("unknown section", ["laser_27k", "--set", "numeric.scheme=BSH"], "unknown section [numeric] (did you mean 'numerics'?)"),
    ("unknown key", ["laser_27k", "--set", "numerics.schem=BSH"], "unknown key numerics.schem (did you mean 'scheme'?)"),
    ("unknown effect", ["laser_27k", "--set", "effects.lazer.power=5"], "unknown effect [effects.lazer] (did you mean 'laser'?)"),
    ("unknown effect key", ["laser_27k", "--set", "effects.laser.powr=5"], "unknown key effects.laser.powr (did you mean 'power'?)"),
    ("unknown pulse key", ["gaussian_pulse", "--set", "lattice.dxx=0.5"], "unknown key lattice.dxx (did you mean 'dx'?)"),
    # wrong types
    ("string for a float", ["laser_27k", "--set", "material.density='steel'"], "material.density = 'steel' must be of type float, not str"),
    ("int for a bool", ["laser_27k", "--set", "numerics.template=1"], "numerics.template = 1 must be of type bool, not int"),
    ("float for an int", ["laser_27k", "--set", "parallel.slab_axis=1.5"], "parallel.slab_axis = 1.5 must be of type int, not float"),
    ("number for a string", ["laser_27k", "--set", "numerics.scheme=3"], "numerics.scheme = 3 must be of type str, not int"),
    ("list for a float", ["laser_27k", "--set", "domain.dx=[1,2]"], "domain.dx = [1, 2] must be of type float, not list"),
    ("bool for a float", ["gaussian_pulse", "--set", "time.tf=true"], "time.tf = True must be of type float, not bool"),
    # NaN and infinity (every key: test_nan_and_inf_are_refused_in_every_numeric_key)
    ("NaN", ["laser_27k", "--set", "material.density=nan"], "material.density = nan must be a finite number"),
    ("infinity", ["gaussian_pulse", "--set", "material.alpha=inf"], "material.alpha = inf must be a finite number"),
    # zero and negative values
    ("zero dx", ["laser_27k", "--set", "domain.dx=0"], "domain.dx = 0.0 must be a positive number"),
    ("negative conductivity", ["laser_27k", "--set", "material.conductivity=-20"], "material.conductivity = -20.0 must be a positive number"),
    ("zero beam radius", ["laser_27k", "--set", "effects.laser.beam_radius=0"], "effects.laser.beam_radius = 0.0 must be a positive number"),
    ("negative end", ["laser_27k", "--set", "time.end=-1"], "time.end = -1.0 must be a positive number"),
    ("negative checkpoint interval", ["laser_27k", "--set", "output.checkpoint_every=-1"], "output.checkpoint_every = -1 must be zero or positive"),
    ("one RKC stage", ["laser_27k", "--set", "numerics.rkc_stages=1"], "numerics.rkc_stages = 1: use 0"),
    ("negative seed", ["gaussian_pulse", "--set", "lattice.seed=-1"], "lattice.seed = -1 must lie in [0, 2^63)"),
    ("negative temperature", ["laser_27k", "--set", "material.initial_temperature=-5"], "is not a temperature: it must be above 0 K"),
    ("zero chi", ["gaussian_pulse", "--chi", "0"], "numerics.chi = 0.0 must be a positive number"),
    # values too large
    ("huge h/dx", ["laser_27k", "--set", "numerics.h_over_dx=10"], "numerics.h_over_dx = 10.0 gives about 33,510 neighbours"),
    ("more memory than the machine", ["laser_27k", "--set", "domain.lx=1e-2", "--set", "domain.ly=1e-2"], "GB on one node"),
    ("too many steps", ["laser_27k", "--set", "time.end=100.0", "--set", "effects.laser.end=100.0"], "time.end = 100.0 s needs"),
    ("too many RKC stages", ["laser_27k", "--set", "numerics.rkc_stages=99999"], "a whole number from 2 to 1000"),
    ("seed beyond 64 bits", ["gaussian_pulse", "--set", "lattice.seed=99999999999999999999"], "must lie in [0, 2^63)"),
    ("dx larger than the box", ["laser_27k", "--set", "domain.dx=1.0"], "is larger than the box side x"),
    ("dx not dividing the box", ["gaussian_pulse", "--dx", "0.3"], "lattice.dx = 0.3 does not divide the box side x"),
    ("chi above the stability limit", ["laser_27k", "--chi", "2.0"], "numerics.chi = 2.0 is above the stability limit"),
    # values that contradict each other
    ("melting below initial", ["laser_27k", "--set", "material.melting_temperature=200"], "must be above material.initial_temperature"),
    ("pulse ends before it starts", ["laser_27k", "--set", "effects.laser.start=1e-4", "--set", "effects.laser.end=5e-5"], "effects.laser.end = 5e-05 s must be after"),
    ("beam off the sheet", ["laser_27k", "--set", "effects.laser.offset_y=150e-6"], "put the beam axis off the top face"),
    ("mirror walls with full volumes", ["laser_27k", "--set", "numerics.volumes='full'"], "numerics.walls = 'mirror' needs numerics.volumes = 'cell'"),
    ("unknown choice", ["laser_27k", "--scheme", "SPH"], "numerics.scheme = 'SPH' is not known (did you mean 'BSH'?)"),
    # the physics beyond the seed (materials, enthalpy, removal models)
    ("negative latent heat", ["laser_27k", "--set", "material.latent_heat_fusion=-2.7e5"], "material.latent_heat_fusion = -270000.0 must be zero or positive"),
    ("liquidus below the solidus", ["laser_27k", "--set", "material.solidus_temperature=1700", "--set", "material.liquidus_temperature=1650"], "material.liquidus_temperature = 1650.0 K is below material.solidus_temperature = 1700.0 K"),
    ("table not increasing in T", ["laser_27k", "--set", "material.conductivity_table=[[300,13],[1700,30],[1200,25]]"], "material.conductivity_table is not increasing in T: point 2 has T = 1200.0 K"),
    ("a table that is a number", ["laser_27k", "--set", "material.heat_capacity_table=470"], "material.heat_capacity_table = 470 must be a list"),
    ("unknown material", ["laser_27k", "--set", "material.name='ss361l'"], "material.name = 'ss361l' is not a built-in material (did you mean 'ss316l'?)"),
    ("vaporisation without a boiling point", ["laser_27k", "--set", "effects.enthalpy.latent_heat=true", "--set", "material.latent_heat_fusion=2.7e5", "--set", "effects.removal.model='vaporisation'"], "effects.removal.model = 'vaporisation' needs material.boiling_temperature"),
    ("melt removal without the enthalpy", ["laser_27k", "--set", "effects.removal.model='melt'"], "effects.removal.model = 'melt' needs [effects.enthalpy]"),
    ("unknown removal model", ["laser_27k", "--set", "effects.removal.model='ablate'"], "effects.removal.model = 'ablate' is not known"),
    ("enthalpy without latent heat or tables", ["laser_27k", "--set", "effects.enthalpy.latent_heat=true"], "[effects.enthalpy] needs a material with a latent heat"),
    ("unknown coupling", ["laser_27k", "--set", "numerics.coupling='pair'"], "numerics.coupling = 'pair' is not known (did you mean 'pairs'?)"),
    # workpieces from mesh files and primitives
    ("mesh not closed", ["{tmp}/mesh.toml", "--set", "domain.mesh='{tmp}/open.stl'"], "is not closed: 3 edges belong to one triangle only"),
    ("mesh not a manifold", ["{tmp}/mesh.toml", "--set", "domain.mesh='{tmp}/fins.stl'"], "is not a manifold: 1 edges are shared by more than two triangles"),
    ("mesh with mixed orientations", ["{tmp}/mesh.toml", "--set", "domain.mesh='{tmp}/mixed.stl'"], "its triangles are not consistently oriented"),
    ("mesh smaller than a few dx", ["{tmp}/mesh.toml", "--set", "domain.dx=30e-6"], "less than 4 lattice steps; use dx <= 2.5e-05"),
    ("mesh without units", ["{tmp}/meshnounits.toml"], "needs domain.units: 'm', 'mm' or 'um'"),
    ("mesh with unknown units", ["{tmp}/mesh.toml", "--set", "domain.units='inch'"], "domain.units = 'inch' is not known"),
    ("mesh file missing", ["{tmp}/mesh.toml", "--set", "domain.mesh='{tmp}/nosuch.stl'"], "nosuch.stl': no such file"),
    ("mesh file unreadable", ["{tmp}/mesh.toml", "--set", "domain.mesh='{tmp}/garbage.stl'"], "cannot be read as a mesh"),
    ("mesh of unknown format", ["{tmp}/mesh.toml", "--set", "domain.mesh='{tmp}/part.xyz'"], "unknown mesh format '.xyz'"),
    ("mesh with a box size", ["{tmp}/meshboxsize.toml"], "domain.lx sizes the box"),
    ("mesh with mirror walls", ["{tmp}/meshmirror.toml"], "has no mirror planes: set numerics.walls = 'one_sided'"),
    ("beam misses the part", ["{tmp}/meshbeam.toml"], "where it misses the part"),
    ("parts that start with a difference", ["{tmp}/partsdifference.toml"], "domain.parts[0].operation must be 'union'"),
    ("part thinner than a support", ["{tmp}/thinplate.toml", "--set", "numerics.h_over_dx=2.0"], "has no particle whose whole kernel support"),
    ("held top face on a part", ["{tmp}/mesh.toml", "--set", "effects.fixed_temperature.top=400"], "a part (domain.mesh or domain.parts) has none: use surface"),
    # bad --set syntax
    ("override without =", ["laser_27k", "--set", "numerics"], "override 'numerics' must look like section.key=value"),
    ("override without a section", ["laser_27k", "--set", "foo=1"], "override 'foo=1' must look like section.key=value"),
    ("override with an empty part", ["laser_27k", "--set", "numerics.=5"], "every part of 'numerics.' named"),
    ("override into a value", ["laser_27k", "--set", "numerics.scheme.x=1"], "numerics.scheme is a value, not a table"),
    # the command line
    ("unknown option", ["laser_27k", "--bogus"], "unrecognized arguments: --bogus"),
    ("a flag of another case", ["laser_27k", "--arrangement", "regular"], "--arrangement does not apply to case 'sheet'"),
    ("--out at a file", ["{tmp}/sheet.toml", "--out", "{tmp}/sheet.toml"], "exists and is not a directory"),
    ("--out below a file", ["{tmp}/sheet.toml", "--out", "{tmp}/sheet.toml/out"], "cannot be created"),
    ("--restart without a checkpoint", ["--restart", "{tmp}"], "no complete checkpoint there"),
    ("--restart of a broken checkpoint", ["--restart", "{tmp}/broken"], "cannot be read"),
    ("--restart with a scene", ["laser_27k", "--restart", "{tmp}"], "--restart DIR takes the scene"),
    ("--json into a missing directory", ["{tmp}/sheet.toml", "--json", "{tmp}/no/such/r.json"], "cannot be written"),
]
SAMPLE = ["unknown case", "malformed TOML", "chi above the stability limit", "--out at a file",
          "--restart without a checkpoint"]


@pytest.fixture
def files(tmp_path):
    for name, text in FILES.items():
        data = text if isinstance(text, bytes) else text.encode()
        (tmp_path / name).write_bytes(data)
    broken = tmp_path / "broken" / "checkpoints"
    (broken / "step_000004").mkdir(parents=True)
    (broken / "latest").write_text("step_000004\n")
    (broken / "step_000004" / "state.json").write_text("{not json")
    return tmp_path


def argv(case, tmp):
    return [a.replace("{tmp}", str(tmp)) for a in case[1]]


def check(case, code, err, elapsed, tmp):
    name, _, message = case
    lines = [line for line in err.splitlines() if line.startswith("psph: error: ")]
    assert code == 2, f"{name}: exit {code}: {err[-2000:]}"
    assert len(lines) == 1 and message in lines[0], f"{name}: {err[-2000:]}"
    assert "Traceback" not in err
    assert elapsed < LIMIT_S
    assert not (tmp / "out").exists() and not (tmp / "sheet.toml" / "out").exists()


def test_there_are_at_least_forty_kinds():
    assert len(CASES) >= 40 and len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_exits_2_with_one_line(case, files):
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "psph", *argv(case, files), "--check"],
                          cwd=files, env=ENV, capture_output=True, text=True, timeout=120)
    check(case, proc.returncode, proc.stderr, time.perf_counter() - start, files)
    assert proc.stderr.count("\n") == 1 and proc.stdout == ""


@pytest.mark.slow
@pytest.mark.parametrize("ranks", [2, 3])
@pytest.mark.parametrize("name", SAMPLE)
def test_bad_input_exits_2_on_every_rank_of_a_job(name, ranks, files):
    case = next(c for c in CASES if c[0] == name)
    start = time.perf_counter()
    proc = subprocess.run(["mpirun", "-n", str(ranks), sys.executable, "-m", "psph",
                           *argv(case, files)], cwd=files, env=ENV, capture_output=True,
                          text=True, timeout=120)
    check(case, proc.returncode, proc.stderr, time.perf_counter() - start, files)


@pytest.mark.slow
def test_too_many_ranks_for_the_planes_is_bad_input(files):
    case = ("too many ranks", [], "cannot split 5 lattice planes along y among 6 ranks")
    proc = subprocess.run(["mpirun", "-n", "6", sys.executable, "-m", "psph",
                           str(files / "sheet.toml")], cwd=files, env=ENV,
                          capture_output=True, text=True, timeout=120)
    check(case, proc.returncode, proc.stderr, 0.0, files)


@pytest.mark.mpi
def test_every_kind_exits_2_on_every_rank_in_process(tmp_path_factory, comm):
    """All kinds under ``mpirun -n 2``, each run in this process on every rank: every
    rank returns 2, the root prints one line, the others nothing."""
    from psph.__main__ import main

    tmp = Path(comm.bcast(str(tmp_path_factory.mktemp("bad")) if comm.is_root else None))
    if comm.is_root:
        for name, text in FILES.items():
            (tmp / name).write_bytes(text if isinstance(text, bytes) else text.encode())
        broken = tmp / "broken" / "checkpoints" / "step_000004"
        broken.mkdir(parents=True)
        (broken.parent / "latest").write_text("step_000004\n")
        (broken / "state.json").write_text("{not json")
    comm.barrier()
    failures = []
    for case in CASES:
        err = io.StringIO()
        start = time.perf_counter()
        with contextlib.redirect_stderr(err):
            code = main([*argv(case, tmp), "--check"])
        elapsed = time.perf_counter() - start
        text = err.getvalue()
        expected = 1 if comm.is_root else 0
        if not (code == 2 and text.count("psph: error: ") == expected and case[2] in text
                if comm.is_root else code == 2 and text == ""):
            failures.append((case[0], code, text))
        if elapsed > LIMIT_S:
            failures.append((case[0], "slow", elapsed))
    assert comm.all(not failures), comm.allgather(failures)


def numeric_keys():
    """``(case, dotted key)`` of every float key of every case and effect."""
    from psph import config
    from psph.config.effects.schemas import schemas

    out = []
    for case, cls in config.cases().items():
        for f in dataclasses.fields(cls):
            section = typing.get_type_hints(cls)[f.name]
            if dataclasses.is_dataclass(section):
                hints = typing.get_type_hints(section)
                out += [(case, f"{f.name}.{g.name}") for g in dataclasses.fields(section)
                        if hints[g.name] is float]
    for name, params in schemas().items():
        hints = typing.get_type_hints(params)
        out += [("sheet", f"effects.{name}.{g.name}") for g in dataclasses.fields(params)
                if hints[g.name] is float]
    return out


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_nan_and_inf_are_refused_in_every_numeric_key(value):
    import psph
    from psph.errors import SceneError

    keys = numeric_keys()
    assert len(keys) > 30
    scene = {"sheet": "laser_27k", "gaussian_pulse": "gaussian_pulse"}
    for case, key in keys:
        with pytest.raises(SceneError, match=f"{key} = {value.lstrip('-')}|{key} = -inf"):
            psph.load(scene[case], [f"{key}={value}"])
