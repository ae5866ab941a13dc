"""The indentation study of Párraga Quiroga et al. (2017), Section 2.3: set-up and one run.

A quarter cartilage plug (radius 2.75 mm, 1 mm thick) on bone (bottom fixed, impermeable), with
symmetry planes x = 0 and y = 0 and a free-draining lateral surface, first swells freely in
0.15 M saline (top and lateral surfaces in the bath), then is indented on its axis by a rigid,
frictionless hemisphere (radius 1 mm) moving down at a constant speed to 0.3 mm (30 % of the
thickness). The top drains where it is out of contact and is sealed under the indenter. The
material is the full FRPVES model with non-local damage.
"""

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.checkpoint import Checkpoint, refuse_unresumable
from cartilage_fem.composition import Composition, depth_from_coordinate
from cartilage_fem.contact import DrainedOutsideContact, RigidSphereContact
from cartilage_fem.damage import Damage, DamageParameters
from cartilage_fem.errors import InputError
from cartilage_fem.fibres import FibreNetwork
from cartilage_fem.io import ScalarHistory, XDMFSeries
from cartilage_fem.materials.frpves import FRPVESMaterial
from cartilage_fem.parameters import TABLE_1, FRPVESParameters
from cartilage_fem.plug_mesh import quarter_plug
from cartilage_fem.postprocessing import evaluate_at_points
from cartilage_fem.problem import BiphasicProblem, Discretisation
from cartilage_fem.solver import reused_factorisation_options
from cartilage_fem.swelling import swell_to_equilibrium
from cartilage_fem.time_stepping import TimeStepping, run

PAPER_RATES = (5.0, 15.0, 60.0, 120.0)  # mm/min


@dataclass(frozen=True)
class IndentationStudy:
    """One indentation run. Lengths in mm, speed in mm/min, penalty in MPa/mm."""

    rate: float = 5.0
    depth: float = 0.3
    indenter_radius: float = 1.0
    plug_radius: float = 2.75
    thickness: float = 1.0
    level: str = "coarse"
    cell_type: str = "tetrahedron"
    penalty: float = 2000.0  # 0.01 mm penetration at 20 MPa: 3 % of the 0.3 mm depth
    augmentations: int = 0  # augmented-Lagrangian updates per step (0: pure penalty)
    penetration_tolerance: float = 1.0e-3  # mm, where augmenting stops
    steps: int = 30  # time steps during the ramp (at most; smaller ones when damage needs them)
    factorisation_lag: int = 1  # Newton iterations per LU factorisation (see reused_factorisation_options)
    parameters: FRPVESParameters = TABLE_1
    damage: DamageParameters = field(default_factory=DamageParameters)

    def __post_init__(self):
        if not self.rate > 0:
            raise InputError(f"indentation speed must be > 0 mm/min, got {self.rate}")
        if not 0 < self.depth < self.thickness:
            raise InputError(f"indentation depth {self.depth} mm must lie in (0, thickness = {self.thickness} mm)")
        if not 0 < self.indenter_radius < self.plug_radius:
            raise InputError(f"the indenter (radius {self.indenter_radius} mm) must be smaller than the plug "
                             f"(radius {self.plug_radius} mm)")
        if self.steps < 1 or not self.penalty > 0:
            raise InputError("need steps >= 1 and penalty > 0")
        if self.augmentations < 0 or not self.penetration_tolerance > 0:
            raise InputError("need augmentations >= 0 and penetration_tolerance > 0")
        reused_factorisation_options(self.factorisation_lag)  # raises for a lag < 1

    @property
    def ramp_time(self) -> float:
        return self.depth / (self.rate / 60.0)


REQUIRED_BOUNDARIES = ("bottom", "top", "lateral", "symmetry_x", "symmetry_y")


class Indenter:
    """The sphere's centre over time: it touches the (swollen) surface at t = 0 and moves down."""

    def __init__(self, study: IndentationStudy):
        self.study = study
        # far above (finite: the contact normal is (x - c)/|x - c|) until the swollen surface is known
        self.touch_height = 10.0 * (study.thickness + study.indenter_radius)

    def centre(self, t: float) -> tuple:
        s = self.study
        return (0.0, 0.0, self.touch_height + s.indenter_radius - s.rate / 60.0 * max(t, 0.0))

    def indentation(self, t: float) -> float:
        return min(self.study.rate / 60.0 * t, self.study.depth)


def build(study: IndentationStudy, comm, domain=None):
    """(problem, material, indenter, swelling conditions) for a study; domain: a mesh of your own
    with the same boundary names, else the study's quarter plug."""
    domain = domain or quarter_plug(comm, study.level, radius=study.plug_radius, thickness=study.thickness,
                                    cell_type=study.cell_type)
    missing = [name for name in REQUIRED_BOUNDARIES if name not in domain.boundaries]
    if missing:
        raise InputError(f"the mesh lacks the boundary tags {missing} (needs {list(REQUIRED_BOUNDARIES)})")
    degree = Discretisation().quadrature_degree
    depth = depth_from_coordinate(domain.mesh, surface=study.thickness, bone=0.0)
    material = FRPVESMaterial(Composition.from_depth(depth, degree), FibreNetwork.arcade(depth),
                              study.parameters, Damage(study.damage))
    indenter = Indenter(study)
    contact = RigidSphereContact("top", study.indenter_radius, indenter.centre, study.penalty,
                                 study.augmentations, study.penetration_tolerance)
    supports = [bc.Displacement("bottom"), bc.Displacement("symmetry_x", component=0),
                bc.Displacement("symmetry_y", component=1), bc.Drained("lateral"), bc.Sealed("bottom")]
    loading = supports + [contact, DrainedOutsideContact(contact)]
    swelling = supports + [bc.Drained("top")]
    # Where a node enters contact the consistent penalty tangent is indefinite sideways and the
    # backtracking line search crawls: on the 5k plug steps failed after 25 iterations at any dt
    # (the stepper crept up to one indenter position), and the Hertz test saw the same. Full
    # Newton steps pass there in 4-5 iterations. Steps towards J = n_s0 are still shortened by the
    # problem's step limiter (a pre-check, not a line search), and a failed step is cut back.
    options = {"snes_linesearch_type": "basic", **reused_factorisation_options(study.factorisation_lag)}
    problem = BiphasicProblem(domain, material, material.permeability(), loading, petsc_options=options)
    return problem, material, indenter, swelling


COLUMNS = ["t_s", "indentation_mm", "force_N", "contact_radius_mm", "penetration_mm", "newton_iterations",
           "collagen_damaged_volume_fraction", "collagen_max_damage",
           "matrix_damaged_volume_fraction", "matrix_max_damage", "depth_of_max_collagen_damage_on_axis"]


CHECKPOINT_EVERY = 20  # steps, besides every output time


def run_study(study: IndentationStudy, out: Path, comm, log=None, domain=None, resume: bool = False) -> dict:
    """Swell, indent, and write solution.xdmf, history.csv (per step) and summary.json into out.

    Forces are of the full plug (4 x the quarter); damage scalars are "under the indenter": within
    the indenter's radius of the axis. A checkpoint (out/checkpoint) is written at every output
    time and every CHECKPOINT_EVERY steps; resume=True returns a finished run's summary without
    work, or continues a stopped one from its checkpoint (same mesh and number of ranks)."""
    summary_file = out / "summary.json"
    if resume and comm.bcast(summary_file.exists() if comm.rank == 0 else None):
        if log:
            log(f"indentation at {study.rate:g} mm/min: finished before ({summary_file})")
        return comm.bcast(json.loads(summary_file.read_text()) if comm.rank == 0 else None)
    if resume:  # before the set-up and the swelling, which take minutes on the finer plugs
        refuse_unresumable(out / "checkpoint", comm, [out / "history.csv", out / "solution.xdmf"])
    start = time.perf_counter()
    problem, material, indenter, swelling = build(study, comm, domain)
    if log:
        log(f"indentation at {study.rate:g} mm/min: {problem.domain.mesh.topology.index_map(3).size_global} "
            f"cells on {comm.size} rank(s); free swelling")
    swell_to_equilibrium(problem, material, swelling, tolerance=1e-6, log=None)
    top = evaluate_at_points(problem.displacement, [[0.0, 0.0, study.thickness]])[0]
    indenter.touch_height = study.thickness + top[2]
    problem.set_time(0.0, 1.0)

    out.mkdir(parents=True, exist_ok=True) if comm.rank == 0 else None
    record = StepRecorder(study, problem, material, indenter, out, comm, resume, start, log)
    earlier = record.earlier  # what a resumed run had done (nothing for a new one)
    ramp = study.ramp_time
    outputs = [ramp * f for f in (5 / 30, 10 / 30, 15 / 30, 20 / 30, 25 / 30, 27.5 / 30, 1.0)]
    stepping = TimeStepping(dt_initial=earlier["dt"], dt_max=ramp / study.steps, dt_min=1e-6 * ramp)
    # run() logs every step and every cut-back; record() logs the steps, richer: pass the cut-backs
    cutbacks = (lambda message: log(message) if "failed" in message else None) if log else None
    steps = run(problem, ramp, stepping, output_times=outputs, on_step=record, t_start=earlier["t"], log=cutbacks)
    last = record.close()
    summary = {"study": asdict(study),  # every setting, Table 1 and the damage parameters included
               "steps": earlier["steps"] + len(steps), "total_newton_iterations": record.newton_iterations,
               "wall_time_s": earlier["wall_time_s"] + time.perf_counter() - start,
               "resumed_from_t_s": earlier["t"] if earlier["steps"] else None,
               **{k: last[k] for k in COLUMNS if k != "newton_iterations"}}
    if comm.rank == 0:
        summary_file.write_text(json.dumps(summary, indent=2, default=float))
    return summary


class StepRecorder:
    """What run_study keeps of every accepted step: a history.csv row (COLUMNS), the XDMF fields at
    output times, a checkpoint at output times and every CHECKPOINT_EVERY steps, a progress line.

    On resume, it continues the outputs of the checkpointed run (earlier: what that run had done;
    for a new run, t = 0 and the first step size)."""

    def __init__(self, study, problem, material, indenter, out: Path, comm, resume: bool, start: float, log):
        self.study, self.indenter, self.comm, self.start, self.log = study, indenter, comm, start, log
        self.contact, self.damage = problem.contacts[0], material.damage
        self.checkpoint = Checkpoint(out / "checkpoint", problem)
        self.earlier = {"t": 0.0, "dt": study.ramp_time / study.steps, "steps": 0, "newton_iterations": 0,
                        "wall_time_s": 0.0}
        if resume and self.checkpoint.exists():
            self.earlier = self.checkpoint.load()
            if log:
                log(f"  resuming from the checkpoint at t = {self.earlier['t']:.4g} s (step {self.earlier['steps']})")
            self.xdmf = XDMFSeries(out / "solution.xdmf", problem, append=True)
            self.history = ScalarHistory(out / "history.csv", COLUMNS, comm, keep_until=("t_s", self.earlier["t"]))
        else:
            self.xdmf = XDMFSeries(out / "solution.xdmf", problem)
            self.xdmf.write(0.0)
            self.history = ScalarHistory(out / "history.csv", COLUMNS, comm)
        self.newton_iterations = self.earlier["newton_iterations"]  # running total
        points = self.damage.Q.tabulate_dof_coordinates()[: self.damage.Q.dofmap.index_map.size_local]
        self._on_axis = np.hypot(points[:, 0], points[:, 1]) < 0.1 * study.indenter_radius  # owned points
        self._axis_heights = points[self._on_axis, 2]

    def _under_indenter(self, x):
        return np.hypot(x[0], x[1]) <= self.study.indenter_radius

    def _depth_of_max_collagen_damage_on_axis(self) -> float:
        """Depth (fraction of the thickness) of the largest D_c within 0.1 radius of the axis."""
        D_c = self.damage.collagen_damage()[: self._on_axis.size][self._on_axis]
        local = (D_c.max(initial=-1.0), self._axis_heights[np.argmax(D_c)] if D_c.size else 0.0)
        largest, height = max(self.comm.allgather(local))
        return (self.study.thickness - height) / self.study.thickness if largest > 0 else np.nan

    def __call__(self, info) -> None:
        self.newton_iterations += info.newton_iterations
        summary = self.damage.summary(region=self._under_indenter)
        indentation = self.indenter.indentation(info.t)
        penetration = self.contact.penetration()  # at the face's displacement nodes
        self.history.append(t_s=info.t, indentation_mm=indentation, force_N=-4 * self.contact.force(),
                            contact_radius_mm=np.sqrt(4 * self.contact.contact_area() / np.pi),
                            penetration_mm=penetration, newton_iterations=info.newton_iterations,
                            depth_of_max_collagen_damage_on_axis=self._depth_of_max_collagen_damage_on_axis(),
                            **summary)
        if info.is_output_time:
            self.xdmf.write(info.t)
        if info.is_output_time or info.step % CHECKPOINT_EVERY == 0:
            self.checkpoint.save(info.t, info.next_dt, steps=self.earlier["steps"] + info.step,
                                 newton_iterations=self.newton_iterations,
                                 wall_time_s=self.earlier["wall_time_s"] + time.perf_counter() - self.start)
        if self.log:
            cut = f" ({info.cutbacks} cut-backs)" if info.cutbacks else ""
            self.log(f"  t = {info.t:.4g} s  indentation {indentation:.3f} mm  force "
                     f"{self.history.rows[-1]['force_N']:.3g} N  penetration {penetration:.2g} mm  Newton "
                     f"{info.newton_iterations}{cut}  D_c max {summary['collagen_max_damage']:.3f}  "
                     f"D_m max {summary['matrix_max_damage']:.3f}")

    def close(self) -> dict:
        """Close the files; the last history row."""
        self.xdmf.close()
        self.history.close()
        return self.history.rows[-1]
