"""The shading core: the lecture's model as numpy, and nothing else (no VTK, no trame).

Value types (``material``, ``lights``, ``scene``, with ``limits`` and ``validation``), the
consistency lock (``balance``), what a scene needs (``plan``), the formulas (``shading``) and
their evaluation block by block (``evaluate``, with ``vectors``).  It imports only numpy and
the standard library; every other layer may import it.
"""
