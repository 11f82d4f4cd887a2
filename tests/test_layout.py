"""The house from the door: the import graph runs one way, modules stay small, old paths work.

The rooms, bottom to top (a module may import from its own rank or below, never above):

    utilities (_version, cache, progress, records, store) < model < transcribe < solve < analyse
    < measure, plotting < cli < the package itself (xec_nlp/__init__, _compat)

Imports inside functions count as edges too: a lazy import that hides a circle is
still a circle.
"""
import ast
import importlib
import pathlib
import warnings

import pytest

import xec_nlp
from xec_nlp._compat import MOVED, XECDeprecationWarning

PACKAGE = pathlib.Path(xec_nlp.__file__).parent
RANKS = {"_version": 0, "_threads": 0, "cache": 0, "progress": 0, "store": 0, "records": 0, "workers": 0, "model": 1, "transcribe": 2,
         "solve": 3, "analyse": 4, "measure": 5, "plotting": 5, "testing": 5, "cli": 6, "_compat": 7}
#: the stages of the measurement room, in the order the data walks them (a stage imports
#: only its own and earlier ones)
STAGES = {"read": 0, "edge": 1, "fit": 2, "population": 3, "batch": 3}
MAX_LINES = 400

# the public names of the flat modules before the subpackages (read off the last flat release)
OLD_NAMES = {
    "params": ["DEFAULT_B_OVER_K", "Params", "Units", "b_over_k_from_poisson", "rigidity_from_young"],
    "geometry": ["SPHERE_AREA", "SPHERE_VOLUME", "cap_center_height", "cap_contact_radius_sq",
                 "cap_lateral_area", "cap_profile", "cap_volume", "corrected_area_terms",
                 "corrected_volume_terms", "frustum_volumes", "largest_turn", "macro_contact_angle",
                 "profile_area", "profile_volume", "segment_lengths_sq", "tea_radius",
                 "vertex_curvatures"],
    "energy": ["SNEDDON_NODES", "TERMS", "adhesion", "bulk", "hertz", "sneddon", "surface"],
    "terms": ["ADHESION", "BULK", "CAP_VARIABLES", "DEFAULT_TERMS", "ELASTIC_LAWS", "HERTZ",
              "PARAMETERS", "QUANTITIES", "SNEDDON", "SPLIT_ADHESION", "SPLIT_SURFACE",
              "SPLIT_TERMS", "SURFACE", "Term", "assemble", "elastic_law", "elastic_name",
              "is_custom", "is_default", "model_terms", "upper_bounds"],
    "solution": ["ROW_FIELDS", "SI_FIELDS", "Solution", "SolverError", "TEXT_FIELDS"],
    "problems": ["Layout", "MIN_SEGMENTS", "NLP", "XEC_CONSTRAINTS", "XEC_INEQUALITIES",
                 "mesh_fractions", "tea_layout", "tea_problem", "xec_layout", "xec_problem"],
    "meniscus": ["CONSTRAINTS", "INEQUALITIES", "detach_point", "full_profile",
                 "guess_from_profile", "meniscus_layout", "meniscus_problem",
                 "sphere_volume_below", "transfer"],
    "kernels": ["HESSIAN_MODES", "KINDS", "compiled_kernels", "hessian_mode", "log",
                "profile_hessian", "segment_kernel", "triu_pairs"],
    "starts": ["lay_on_sphere", "node_positions", "pack_xec", "xec_guess_from_cap", "xec_transfer"],
    "ipopt": ["COLD_OPTIONS", "CompiledNLP", "STEP_OPTIONS", "SUCCESS_STATUSES", "WARM_OPTIONS",
              "merged_options", "one_solve_at_a_time"],
    "outcome": ["CHECKED", "COLLAPSED_FOOT", "FOLD_TURN", "finish", "fold_text", "folded",
                "laplace_pressure", "micro_angle", "param_vector", "solution"],
    "tea": ["PI", "cap_height", "energy_on_manifold", "nlp_start", "solve_manifold",
            "young_dupre_height"],
    "solver": ["TEAModel", "XECModel", "cached_tea_model", "cached_xec_model", "solve_tea",
               "solve_xec", "COLD_OPTIONS", "STEP_OPTIONS", "SUCCESS_STATUSES", "WARM_OPTIONS",
               "CompiledNLP"],
    "meniscus_model": ["GelLiftOffError", "LIFT_OFF", "MeniscusModel", "cached_meniscus_model"],
    "continuation": ["MODELS", "Sweep", "VARIABLES", "continuation", "grid", "point_params"],
    "landscape": ["ActiveSet", "DegenerateActiveSetError", "KKTFunctions", "OUTPUTS", "PARAMETERS",
                  "ReducedHessian", "active_set", "kkt_functions", "kkt_residuals",
                  "reduced_hessian", "sensitivity"],
    "bands": ["EnergyBand", "constrained_profile", "energy_band", "tea_energy_map"],
    "reference": ["ReferenceSolution", "solve_reference"],
    "fitting": ["LevelledEdge", "ProfileFit", "ProfileLibrary", "build_library", "curve_distance",
                "default_library", "fit_profile", "level_edge", "render_side_view", "resample",
                "sample_edge", "similarity", "synthetic_edge"],
    # the measurement room's modules before its stages (release 0.1)
    "measure.image": ["edges_from_image", "fit_image", "fit_edge_map", "EdgeMap", "air_side",
                      "check_pixel_size", "CONTACT_MASK_PX"],
    "measure.edges": ["LevelledEdge", "level_edge", "level_on_line", "near_contacts", "thinned"],
    "measure.segment": ["load_image", "segment", "phases", "contour_points", "quarter_turns"],
    "measure.field": ["read_field", "Field", "FieldObject", "object_points"],
    "measure.field_fit": ["fit_field", "FieldFit", "SphereResult"],
    "measure.microscope": ["open_recording", "Recording"],
    "measure.substrate": ["find_substrate", "circle_fit"],
    "measure.glass": ["glass_shift", "glass_moved"],
    "measure.contact": ["contact_angles", "side_angle"],
    "measure.objective": ["Objective", "residuals", "levenberg_marquardt"],
    "measure.library": ["ProfileLibrary", "build_library", "default_library"],
    "measure.start": ["library_starts"],
    "measure.attempt": ["fit_from", "MISFIT_LIMIT"],
    "measure.uncertainty": ["covariance", "k_upper_bound"],
    "measure.synthetic": ["render_side_view", "render_field", "sample_edge", "synthetic_edge"],
}
OLD_ALL = ["Params", "Units", "b_over_k_from_poisson", "Solution", "SolverError", "TEAModel",
           "XECModel", "solve_tea", "solve_xec", "continuation", "continuation_grid", "Sweep",
           "reduced_hessian", "sensitivity", "DegenerateActiveSetError", "energy_band",
           "build_library", "fit_profile", "fit_image", "edges_from_image", "fit_population",
           "level_edge", "ProfileStore", "load_profiles", "MeniscusModel", "GelLiftOffError",
           "__version__"]


def _modules():
    """``{dotted name: path}`` of every module of the package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imports(name, path, modules):
    """The package's modules that ``name`` imports, anywhere in its body."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "xec_nlp"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.split(".")[0] != "xec_nlp":
                continue
            for alias in node.names:         # ``from . import geometry`` names a submodule
                sub = f"{module}.{alias.name}"
                found.add(sub if sub in modules else module)
    return {m for m in found if m in modules and m != name}


def _rank(module):
    parts = module.split(".")
    if len(parts) == 1:
        return 8                             # the package's own __init__: the top
    return RANKS[parts[1]]


def test_imports_run_down_the_rooms_and_never_in_a_circle():
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    upward = [(a, b) for a, deps in graph.items() for b in deps if _rank(a) < _rank(b)]
    assert not upward, f"imports that run up the rooms: {upward}"
    # a circle: depth-first search for a back edge
    state, stack = {}, []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph[node]):
            if state.get(dep) == 1:
                raise AssertionError("import circle: " + " -> ".join(stack[stack.index(dep):] + [dep]))
            if dep not in state:
                visit(dep)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)


def _stage(module):
    parts = module.split(".")
    return STAGES.get(parts[2]) if len(parts) > 2 and parts[1] == "measure" else None


def test_the_measurement_room_is_walked_in_its_stages():
    """read -> edge -> fit -> population, batch: no stage imports a later one (lazy
    imports count), and every module of measure/ is in a stage."""
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    inside = [m for m in modules if m.startswith("xec_nlp.measure.")]
    assert inside and all(_stage(m) is not None for m in inside), \
        [m for m in inside if _stage(m) is None]
    backward = [(a, b) for a in inside for b in graph[a]
                if _stage(b) is not None and _stage(b) > _stage(a)]
    assert not backward, f"a stage imports a later one: {backward}"
    # not vacuous: the fit does import the edge stage, the edge stage the read stage
    assert "xec_nlp.measure.edge.levelled" in graph["xec_nlp.measure.fit.profile"]
    assert "xec_nlp.measure.read.segment" in graph["xec_nlp.measure.edge.edge_map"]
    assert _stage("xec_nlp.measure.fit.view") > _stage("xec_nlp.measure.edge.edge_map")


def test_the_layer_check_sees_a_circle_and_an_upward_import():
    """The checks above would fail on a bad edge (they are not vacuous)."""
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    assert "xec_nlp.model.terms" in graph["xec_nlp.transcribe.profile"]
    assert "xec_nlp.solve.api" in graph["xec_nlp.measure.fit.profile"]
    assert _rank("xec_nlp.model.params") < _rank("xec_nlp.solve.api")


def test_every_module_is_short():
    long = {name: n for name, path in _modules().items()
            if (n := len(path.read_text().splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def test_only_the_image_room_imports_scikit_image_and_only_figures_import_matplotlib():
    modules = _modules()
    for name, path in modules.items():
        text = path.read_text()
        tree = ast.parse(text)
        roots = {a.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                 for a in node.names}
        roots |= {node.module.split(".")[0] for node in ast.walk(tree)
                  if isinstance(node, ast.ImportFrom) and node.module and not node.level}
        if roots & {"skimage", "tifffile", "bioio", "imageio", "av"}:
            # the file readers and scikit-image: the read stage (and the test renderer)
            assert name.startswith(("xec_nlp.measure.read.", "xec_nlp.testing.")), name
        if "matplotlib" in roots:
            assert name.startswith(("xec_nlp.plotting", "xec_nlp.cli.")), name


def test_the_public_api_is_unchanged():
    assert set(OLD_ALL) <= set(xec_nlp.__all__)
    for name in OLD_ALL:
        assert getattr(xec_nlp, name) is not None
    assert callable(xec_nlp.continuation)          # the function, not its module


@pytest.mark.parametrize("old", sorted(OLD_NAMES))
def test_old_module_paths_still_work_with_a_deprecation_warning(old):
    assert old in MOVED
    module = importlib.import_module(f"xec_nlp.{old}")
    module.__dict__["_warned"] = False
    with pytest.warns(XECDeprecationWarning, match=f"xec_nlp.{old} is deprecated"):
        getattr(module, OLD_NAMES[old][0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XECDeprecationWarning)
        for name in OLD_NAMES[old]:
            assert getattr(module, name) is not None, (old, name)
        with pytest.raises(AttributeError, match="no attribute"):
            getattr(module, "no_such_name")


def test_old_style_imports():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XECDeprecationWarning)
        from xec_nlp.solver import XECModel, solve_xec     # noqa: F401
        from xec_nlp import fitting
        import xec_nlp.problems as problems
        assert problems.xec_problem(16).nx > 0
        assert fitting.fit_profile is xec_nlp.fit_profile
        assert XECModel is xec_nlp.XECModel
