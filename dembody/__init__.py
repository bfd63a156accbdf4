"""dembody: coupled discrete-element (DEM) and multibody (MBS) simulation of bulk-handling machines.

SI units throughout (m, kg, s, N, Pa, J), float64 by default.
"""

__version__ = "0.1.0"
