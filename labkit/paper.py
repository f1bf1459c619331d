"""The paper's formulas and numbers, in one place (Pereira & Adorno, Table 1, Figure 3, §4).

Every module, test, notebook and hidden check that needs a formula of the paper or one of
its counts takes it from here; the scene file's ``task1`` / ``task2`` are checked against
:data:`PHI1` / :data:`PHI2` by the tests. Propositions are ``object@label``.

>>> SIZES["phi2"], SIZES["phi2 exclusive"]
((8, 20), (8, 19))
"""

CITATION = ("Marcos S. Pereira and Bruno V. Adorno, \"Manipulation Task Planning with Constrained "
            "Kinematic Controller\", Congresso Brasileiro de Automática (CBA), 2020")
"""The paper this course rebuilds (Universidade Federal de Minas Gerais)."""

PHI1 = "E(meat@heat & salad@pers & X E meat@pers)"
"""Eq. (7), Task 1: "First, heat the meat and serve the salad, next serve the meat"."""

PHI2 = ("E(book@book & !salad@pers & !meat@heat & X E(book@book & E salad@pers & E meat@heat"
        " & X E(book@book & salad@pers & X E(salad@pers & meat@pers))))")
"""Eq. (8), Task 2: "First, move the book to the book region. Next, serve the salad and heat
the meat in any order. Afterward, serve the meat while the salad is being eaten. Keep the
book on the book position during the whole task execution"."""

PHI2_TIGHTENED = ("(!meat@pers U meat@heat) & (!meat@pers U salad@pers) & "
                  "((!salad@pers & !meat@heat & !meat@pers) U "
                  "(book@book & (book@book U (book@book & salad@pers & meat@pers))))")
"""Task 2 as the English says it (notebook 04): eq. (8) lets a shortest plan serve the meat
raw, since nothing in (8) orders the heating before the serving; this formula does."""

FIG3 = "E p0 & E p1 & E p2"
"""Figure 3: eventually p0, p1 and p2, in any order."""

PHI2_OBJECTS = (("meat@heat", "meat@pers"), ("salad@pers",), ("book@book",))
"""φ2's propositions grouped by object: at most one of a group holds (an object is in one place)."""

FIG3_EXCLUSIVE = (("p0", "p1", "p2"),)
"""Figure 3's propositions taken as mutually exclusive."""

SIZES = {
    "phi1": (3, 5),
    "phi2": (8, 20),
    "fig3": (8, 27),
    "phi2 exclusive": (8, 19),
    "fig3 exclusive": (8, 20),
}
"""DFA (states, edges) of the formulas; an edge merges all letters between two states."""

FORMULAS = {
    "phi1": (PHI1, None),
    "phi2": (PHI2, None),
    "fig3": (FIG3, None),
    "phi2 exclusive": (PHI2, PHI2_OBJECTS),
    "fig3 exclusive": (FIG3, FIG3_EXCLUSIVE),
}
"""name -> (formula, exclusive groups or None): the rows of :data:`SIZES`."""

TABLE1 = {
    "task1": {"formula": PHI1, "states": 3, "edges": 5, "product_nodes": 16975,
              "mean_s": 1.65418, "sd_s": 0.152028},
    "task2": {"formula": PHI2, "states": 8, "edges": 20, "product_nodes": 25098,
              "mean_s": 2.40551, "sd_s": 0.203752},
}
"""Table 1 of the paper (C++, Boost Graph Library, Spot; 50 runs): DFA size, |V_P|, seconds."""
