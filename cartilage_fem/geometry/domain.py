"""Meshes with named boundary tags, and the checks every mesh passes before it is used."""

from dataclasses import dataclass, field
from pathlib import Path

import basix
import numpy as np
from dolfinx import fem, mesh
from mpi4py import MPI

from cartilage_fem.errors import InputError


@dataclass
class Domain:
    """A mesh, its facet tags and the names of the tags (e.g. {"top": 6}).

    Attributes:
        mesh: the 3-D dolfinx mesh (tetrahedra or hexahedra; lengths in mm).
        facet_tags: the MeshTags of the boundary facets.
        boundaries: boundary name to facet tag.
        cell_tags: the MeshTags of the cells, or None.

    Raises:
        InputError: a mesh that fails check_mesh.
    """

    mesh: mesh.Mesh
    facet_tags: mesh.MeshTags
    boundaries: dict[str, int] = field(default_factory=dict)
    cell_tags: mesh.MeshTags | None = None

    def __post_init__(self):
        check_mesh(self.mesh)

    def tag(self, name_or_tag: str | int) -> int:
        """The integer facet tag for a boundary name or tag; InputError if no facet carries it.

        Args:
            name_or_tag: a name of boundaries, or a facet tag.

        Returns:
            The facet tag.

        Raises:
            InputError: an unknown name, or a tag on no facet of the mesh (on any rank).
        """
        if isinstance(name_or_tag, str):
            if name_or_tag not in self.boundaries:
                raise InputError(
                    f"unknown boundary name {name_or_tag!r}; this domain has {sorted(self.boundaries)}"
                )
            tag = self.boundaries[name_or_tag]
        else:
            tag = int(name_or_tag)
        if tag not in self.present_tags():
            raise InputError(
                f"facet tag {tag} ({name_or_tag!r}) is on no facet of the mesh; "
                f"tags present: {sorted(self.present_tags())}"
            )
        return tag

    def present_tags(self) -> set[int]:
        """Facet tag values used on any rank (collective).

        Returns:
            The set of tag values.
        """
        comm = self.mesh.comm
        local = set(int(v) for v in np.unique(self.facet_tags.values))
        return set().union(*comm.allgather(local))

    def facets(self, tag: int) -> np.ndarray:
        """The facets carrying a tag.

        Args:
            tag: an integer facet tag (see tag for names).

        Returns:
            The local indices of this rank's facets with that tag.
        """
        return self.facet_tags.find(tag)


# Tags of the six faces of a box, in the order of create_box's face list.
BOX_FACES = {"x0": 1, "x1": 2, "y0": 3, "y1": 4, "bottom": 5, "top": 6}


def create_box(
    comm: MPI.Comm,
    extent: tuple[float, float, float],
    cells: tuple[int, int, int],
    cell_type: str = "tetrahedron",
) -> Domain:
    """Box [0, Lx] x [0, Ly] x [0, Lz] (mm), z up, with faces tagged as in BOX_FACES.

    Args:
        comm: the communicator to distribute the mesh over.
        extent: (Lx, Ly, Lz) in mm.
        cells: the number of cells along x, y and z.
        cell_type: "tetrahedron" or "hexahedron".

    Returns:
        A Domain whose boundaries are BOX_FACES (x0, x1, y0, y1, bottom, top).

    Raises:
        InputError: an extent or cell count that is not three positive values, or another cell type.
    """
    if len(extent) != 3 or min(extent) <= 0:
        raise InputError(f"box extent must be three positive lengths, got {extent}")
    if len(cells) != 3 or min(cells) < 1:
        raise InputError(f"box cell counts must be three integers >= 1, got {cells}")
    try:
        ct = mesh.CellType[cell_type]
    except KeyError:
        raise InputError(f"cell_type must be 'tetrahedron' or 'hexahedron', got {cell_type!r}") from None
    msh = mesh.create_box(comm, [np.zeros(3), np.asarray(extent, float)], list(cells), ct)
    fdim = 2
    msh.topology.create_connectivity(fdim, 3)
    found, values = [], []
    for (name, tag), (axis, side) in zip(BOX_FACES.items(), [(a, s) for a in range(3) for s in (0, 1)]):
        coord = extent[axis] * side
        tol = 1e-10 * max(extent)
        facets = mesh.locate_entities_boundary(msh, fdim, lambda x, a=axis, c=coord: np.abs(x[a] - c) < tol)
        found.append(facets)
        values.append(np.full(facets.size, tag, dtype=np.int32))
    facets = np.concatenate(found)  # a (planar) boundary facet lies on exactly one face
    order = np.argsort(facets, kind="stable")
    tags = mesh.meshtags(msh, fdim, facets[order], np.concatenate(values)[order])
    return Domain(msh, tags, dict(BOX_FACES))


def read_gmsh(path: str | Path, comm: MPI.Comm = MPI.COMM_WORLD, boundaries=None) -> Domain:
    """Read a .msh file with physical groups on facets (and optionally cells).

    Args:
        path: the .msh file (read on rank 0).
        comm: the communicator to distribute the mesh over.
        boundaries: names for the facet tags (name to tag); by default the file's physical group
            names.

    Returns:
        A Domain with the file's facet tags and cell tags.

    Raises:
        InputError: on every rank, a file that does not exist, cannot be read, or lacks a physical
            group of 3-D cells or of facets; or a mesh that fails check_mesh.
    """
    from dolfinx.io import gmsh as gmshio

    path = Path(path)
    # Rank 0 reads the file; every rank must learn of a bad file, or the others would wait forever.
    problem = _msh_file_problem(path) if comm.rank == 0 else None
    problem = comm.bcast(problem, root=0)
    if problem:
        raise InputError(f"mesh file {path}: {problem}")
    data = gmshio.read_from_msh(str(path), comm, rank=0, gdim=3)
    if boundaries is None:
        boundaries = {name: tag for name, (dim, tag) in data.physical_groups.items() if dim == 2}
    return Domain(data.mesh, data.facet_tags, dict(boundaries), data.cell_tags)


def _msh_file_problem(path: Path) -> str | None:
    """What makes a .msh file unusable as a tagged 3-D mesh, or None."""
    if not path.is_file():
        return "file does not exist"
    import gmsh

    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.merge(str(path))
        groups = gmsh.model.getPhysicalGroups()
        if not any(dim == 3 for dim, _ in groups):
            return "no physical group of 3-D cells (the volume to compute on)"
        if not any(dim == 2 for dim, _ in groups):
            return "no physical groups on facets (boundary tags)"
    except Exception as exc:  # gmsh raises bare Exceptions carrying its own message
        return f"could not be read ({exc})"
    finally:
        gmsh.finalize()
    return None


def check_mesh(msh: mesh.Mesh) -> None:
    """A 3-D volume mesh whose cells are all valid (non-degenerate, not tangled).

    DOLFINx accepts either orientation of a cell and integrates with ``|det J|``, so a negative det J
    on its own is not an error; a cell is *inverted* when det J changes sign inside it (a tangled
    hexahedron) or vanishes (a flattened cell), since then the map to the reference cell is not
    one-to-one. det J is checked at the cell's vertices, where these defects show.

    Args:
        msh: the mesh.

    Raises:
        InputError: a mesh that is not 3-D, cells that are neither tetrahedra nor hexahedra, or
            inverted or degenerate cells (counted over all ranks).
    """
    tdim, gdim = msh.topology.dim, msh.geometry.dim
    if tdim != 3 or gdim != 3:
        raise InputError(f"a 3-D volume mesh is required, got topological dim {tdim}, geometric dim {gdim}")
    cell = msh.topology.cell_type
    if cell not in (mesh.CellType.tetrahedron, mesh.CellType.hexahedron):
        raise InputError(f"cells must be tetrahedra or hexahedra, got {cell.name}")
    import ufl

    vertices = basix.geometry(getattr(basix.CellType, cell.name))
    detJ = fem.Expression(ufl.JacobianDeterminant(msh), vertices)
    num_cells = msh.topology.index_map(tdim).size_local
    # (a rank may own no cell of a small mesh: its values are an empty (0, vertices) array)
    values = detJ.eval(msh, np.arange(num_cells, dtype=np.int32)).reshape(num_cells, vertices.shape[0])
    # Scale-free: compare |det J| with the cell's size^3 (from the bounding edge length).
    x = msh.geometry.x[msh.geometry.dofmaps[0][:num_cells]]
    size = np.ptp(x, axis=1).max(axis=1) ** 3 if num_cells else np.zeros(0)
    same_sign = (np.all(values > 0, axis=1) | np.all(values < 0, axis=1))
    ok = same_sign & (np.abs(values).min(axis=1) > 1e-10 * size)
    bad = msh.comm.allreduce(int(np.count_nonzero(~ok)), op=MPI.SUM)
    if bad:
        idx = np.flatnonzero(~ok)
        where = f" (first at x = {x[idx[0]].mean(axis=0)})" if idx.size else ""
        raise InputError(f"mesh has {bad} inverted or degenerate cell(s){where}")
