"""The colours every plot of the project shares: Okabe & Ito's colour-blind-safe palette and a fixed colour and
marker per inference method, so a method looks the same in Chapter 3's figures and in the solver comparison."""

# Okabe & Ito's colour-blind-safe palette (black kept for switches)
OKABE_ITO = ("#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#999999")
# per inference method (Chapter 3), the unaries grey: colour and marker; the MAP has its own marker (its curve often
# lies on HOP's) and the solver comparison's `cqp+reduction` is CQP's colour with squares
METHOD_STYLE = {"unary": (OKABE_ITO[7], "o"), "icm": (OKABE_ITO[1], "o"), "mcmc": (OKABE_ITO[2], "o"),
                "lbp": (OKABE_ITO[3], "o"), "qp": (OKABE_ITO[4], "o"), "hop": (OKABE_ITO[0], "o"),
                "cqp": (OKABE_ITO[5], "o"), "cqp+reduction": (OKABE_ITO[5], "s"), "map": (OKABE_ITO[6], "x"),
                "slsqp": ("#000000", "^")}  # the solver comparison's general optimiser (SciPy's SLSQP), in black
