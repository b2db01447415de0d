"""The simulator kernels: generated per compiled system from its traced equations.

The equations live in the components (:mod:`agclab.components`).  The modules of this
package, each one step of the way from them to compiled machine code:

* :mod:`~agclab.kernel.lanes`: the block layout (:data:`BLOCK` candidates advance together,
  one per SIMD lane; :data:`SUB_BLOCK` lanes per vectorised group), the rows of a decaying
  state (:class:`DecayField`) and the candidates' status codes (:class:`Status`);
* :mod:`~agclab.kernel.graph`: every placed block's equations traced once into one
  expression graph (:func:`system_graph`);
* :mod:`~agclab.kernel.emit`: the graph as straight-line code for one candidate
  (:class:`Emitter`, :func:`emit_rhs`);
* :mod:`~agclab.kernel.rk4`: the RK4 stage, the exponential-RK4 decay pass, the fused step,
  the update and divergence check, the sampling instant;
* :mod:`~agclab.kernel.linblock`: decaying states driven by one input and read as one sum (an
  Oustaloup operator's sections), stepped as a linear map with weights set per candidate;
* :mod:`~agclab.kernel.template`: the generated module around them (:func:`generate_source`);
* :mod:`~agclab.kernel.cache`: the module written by the hash of its source and imported
  once, so numba's on-disk cache works across processes (:func:`get_kernels`);
* :mod:`~agclab.kernel.flc`: the fuzzy controller alone, from the same code (:func:`flc_eval`).

The package takes a compiled system (:class:`agclab.compiled.CompiledSystem`) as an
argument and imports nothing above it: not the compiler, the model or the simulator.
"""

from __future__ import annotations

from .cache import cache_dir, get_kernels, import_source
from .emit import Emitter, emit_rhs
from .flc import flc_eval, flc_kernel
from .graph import Graph, system_graph
from .lanes import BLOCK, SUB_BLOCK, DecayField, Status
from .template import generate_source

__all__ = ["BLOCK", "SUB_BLOCK", "Status", "DecayField", "Graph", "system_graph", "Emitter", "emit_rhs", "generate_source",
           "cache_dir", "import_source", "get_kernels", "flc_kernel", "flc_eval"]
