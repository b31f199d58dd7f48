"""The pure-Python reference kernels: the oracles the compiled core is tested against.

- :mod:`~mintet.reference.tetra`: a tetrahedralization with face and edge incidence;
- :mod:`~mintet.reference.flips`: 2-3, 3-2, 2-2 and 4-4 flips with incrementally kept
  candidate sets, and mutation (one flip, random or degree-ranked);
- :mod:`~mintet.reference.crossover`: the SUB crossover by face closure;
- :mod:`~mintet.reference.placing`: the beneath-beyond placing triangulation and pulling;
- :mod:`~mintet.reference.verify`: the exact certificate, which the tool itself uses on
  every result.

They run without the extension ``mintet._core``, draw their random numbers through
anything with a ``random()`` method (a :class:`mintet.rngs.Stream`, or a
``mintet._core.Rng`` to replay the core's draws), and hold no search loop: the
searches are the compiled algorithm objects (see ARCHITECTURE.md).  The package
imports nothing itself, so that :mod:`mintet.hull` may use the placing
construction without an import circle.
"""
