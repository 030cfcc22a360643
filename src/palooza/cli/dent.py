"""``palooza dent``: pull dents out of a painted region of a mesh or a whole shot."""

import click
from rich.console import Console

from palooza.dent import DEFAULT, METHODS
from palooza.shot.dent import dent_file


@click.command("dent")
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Output: a new .obj/.ply, or for USD a layer (.usda/.usdc) over MESH.")
@click.option("--region", required=True,
              help="Vertex-index file (one index, or 'index weight', per line) or, for USD, "
                   "a per-vertex primvar of weights, e.g. primvars:palooza:dentMask.")
@click.option("--prim", default=None, help="USD: prim path of the mesh (default: the only one).")
@click.option("--method", type=click.Choice(list(METHODS)), default=DEFAULT, show_default=True,
              help="Pulling method; the default measures best on benchmarks/bench_dent.py.")
@click.option("--iterations", type=click.IntRange(min=1), default=None,
              help="The method's iteration count (default: its own).")
def command(mesh, output, region, prim, method, iterations):
    """Pull the dents out of REGION of MESH and write OUTPUT; MESH is never modified."""
    n, k, frames = dent_file(mesh, output, region, prim_path=prim, method=method,
                             iterations=iterations)
    Console().print(f"pulled {k} of {n} vertices with {method} over {frames} "
                    f"frame{'s' if frames != 1 else ''} -> {output}")
