"""Plausible wrong solutions of every exercise of the course: the mistakes students make.

Each wrong solution is the reference cell of the exercise with one targeted change (the
``(old, new)`` replacements below), so it is *nearly* right: it runs, returns values of the
right kind and agrees with the reference on many inputs. The hidden checks must give each
one at most a third of the points of the part it gets wrong (test_wrong_solutions.py).
``TRIVIAL`` holds, per exercise, an answer that does no work at all (``return None``, a
constant): it must score 0.
"""

#: exercise id -> {mistake: [(old, new), ...] applied to the reference cell's source}
WRONG = {
    "01-semantics": {
        "weak next (X true at the last position)": [
            ("return i + 1 < n and holds_at(formula.arg, word, i + 1)",
             "return i + 1 >= n or holds_at(formula.arg, word, i + 1)")],
        "Until and Release swapped": [
            ("if isinstance(formula, Until):", "if isinstance(formula, Release):"),
            ("if isinstance(formula, Release):\n        return all(", "if isinstance(formula, Until):\n        return all(")],
        "F and G look at the whole word, not from i": [
            ("return any(holds_at(formula.arg, word, k) for k in range(i, n))",
             "return any(holds_at(formula.arg, word, k) for k in range(n))"),
            ("return all(holds_at(formula.arg, word, k) for k in range(i, n))",
             "return all(holds_at(formula.arg, word, k) for k in range(n))")],
        "Until also needs its left side where the right side holds": [
            ("and all(holds_at(formula.left, word, j) for j in range(i, k))",
             "and all(holds_at(formula.left, word, j) for j in range(i, k + 1))")],
        "Release read as 'right side globally'": [
            ("return all(holds_at(formula.right, word, k)\n                   or any(holds_at(formula.left, word, j) "
             "for j in range(i, k))\n                   for k in range(i, n))",
             "return all(holds_at(formula.right, word, k) for k in range(i, n))")],
    },
    "01-specs": {
        "state formulas, no eventually": [
            ('spec_a = "F cup@tray"', 'spec_a = "cup@tray"'),
            ('spec_b = "F(cup@tray & X F plate@tray)"', 'spec_b = "cup@tray & X plate@tray"'),
            ('spec_d = "F(cup@tray & plate@tray)"', 'spec_d = "cup@tray & plate@tray"'),
            ('spec_e = "F cup@tray & F plate@sink & F book@shelf"', 'spec_e = "cup@tray & plate@sink & book@shelf"')],
        "later read as 'at the same step or later' (spec_b)": [
            ('spec_b = "F(cup@tray & X F plate@tray)"', 'spec_b = "F(cup@tray & F plate@tray)"')],
        "later read as 'at the next step' (spec_b)": [
            ('spec_b = "F(cup@tray & X F plate@tray)"', 'spec_b = "F(cup@tray & X plate@tray)"')],
        "until written with G (spec_c)": [
            ('spec_c = "book@shelf U cup@tray"', 'spec_c = "G book@shelf & F cup@tray"')],
        "together read as 'both eventually' (spec_d)": [
            ('spec_d = "F(cup@tray & plate@tray)"', 'spec_d = "F cup@tray & F plate@tray"')],
        "any order read as this order (spec_e)": [
            ('spec_e = "F cup@tray & F plate@sink & F book@shelf"',
             'spec_e = "F(cup@tray & F(plate@sink & F book@shelf))"')],
    },
    "02-progression": {
        "F forgets to wait (drops the 'or F φ')": [
            ("return disj(progress_one(formula.arg, letter), formula)", "return progress_one(formula.arg, letter)")],
        "X progresses its operand through the same letter": [
            ("return formula.arg\n", "return progress_one(formula.arg, letter)\n")],
        "U ignores its left side": [
            ("conj(progress_one(formula.left, letter), formula))", "formula)")],
        "constants not handled (no row for true and false)": [
            ("    if isinstance(formula, Const):\n        return formula\n", "")],
        "a false proposition keeps waiting": [
            ("return TRUE if formula.name in letter else FALSE", "return TRUE if formula.name in letter else formula")],
    },
    "02-build": {
        "accepting when the rest is 'true' (the flag forgotten)": [
            ("accepting = sorted(i for (psi, ok), i in ids.items() if ok)",
             "accepting = sorted(i for (psi, ok), i in ids.items() if psi == TRUE)"),
            ("from labkit.ltl import all_letters, holds, progress", "from labkit.ltl import TRUE, all_letters, holds, progress")],
        "the flag read from the original formula": [
            ("nxt = (progress(psi, a), holds(psi, [a]))", "nxt = (progress(psi, a), holds(formula, [a]))")],
        "the initial state accepting": [
            ("start = (formula, False)", "start = (formula, True)")],
    },
    "02-minimise": {
        "unreachable states kept": [
            ("order, seen = [dfa[\"initial\"]], {dfa[\"initial\"]}", "order, seen = list(range(dfa[\"states\"])), set(range(dfa[\"states\"]))")],
        "blocks numbered in the input's state order, not breadth first": [
            ("new = {s: ids.setdefault(signature[s], len(ids)) for s in order}",
             "new = {s: ids.setdefault(signature[s], len(ids)) for s in sorted(order)}"),
            ("number, queue = {block[dfa[\"initial\"]]: 0}, [dfa[\"initial\"]]",
             "number, queue = {b: b for b in set(block.values())}, []")],
        "one round of refinement only": [
            ("        if done:\n            break", "        break")],
        "no minimisation (the input renumbered)": [
            ("    while True:\n", "    block = {s: i for i, s in enumerate(order)}\n    while False:\n")],
    },
    "03-validity": {
        "two objects may share a location": [
            ("    if len(set(arrangement)) != len(arrangement):\n        return False\n", "")],
        "the arrangement's locations not checked": [
            ("if len(arrangement) != len(objects) or any(loc not in places for loc in arrangement):",
             "if len(arrangement) != len(objects):")],
        "the held object's action not checked": [
            ("    if (held is not None) != (action in (\"GRASP\", \"HOLD\")):\n        return False\n", "")],
        "no rule for the location after a GRASP or PLACE": [
            ("    if action == \"GRASP\" and ee in arrangement:\n        return False\n", ""),
            ("    if action == \"PLACE\" and ee not in arrangement:\n        return False\n", "")],
    },
    "03-successors": {
        "a complete location graph instead of the star": [
            ("neighbours = list(locations) if ee == \"inter\" else [\"inter\"]",
             "neighbours = [loc for loc in list(locations) + [\"inter\"] if loc != ee]")],
        "GRASP leaves the object where it was": [
            ("out.append((\"GRASP\", ee, objects[i], arr[:i] + (\"inter\",) + arr[i + 1:]))",
             "out.append((\"GRASP\", ee, objects[i], arr))")],
        "PLACE onto an occupied location": [
            ("if action == \"HOLD\" and ee != \"inter\" and ee not in arr:", "if action == \"HOLD\" and ee != \"inter\":")],
        "no GRASP after a PLACE's retreat, nor MOVE after PLACE": [
            ("if action in (\"MOVE\", \"PLACE\"):", "if action == \"MOVE\":")],
    },
    "03-labeling": {
        "the location compared with the label (labels unused)": [
            ("out.add((p, labels.get(arrangement[list(objects).index(obj)]) == lab))",
             "out.add((p, arrangement[list(objects).index(obj)] == lab))")],
        "only the true pairs (L confused with Π)": [
            ("out.add((p, labels.get(arrangement[list(objects).index(obj)]) == lab))",
             "if labels.get(arrangement[list(objects).index(obj)]) == lab:\n            out.add((p, True))")],
        "Π keeps every proposition": [
            ("return {p for p, value in L if value}", "return {p for p, value in L}")],
        "Π returns the pairs": [
            ("return {p for p, value in L if value}", "return {(p, value) for p, value in L if value}")],
    },
    "03-task": {
        "the spoon's order dropped (it only has to reach the tray)": [
            ("(!mug@sink U spoon@tray)", "F spoon@tray")],
        "served and rinsed in any order": [
            ("F(mug@sink & F mug@pers)", "F mug@sink & F mug@pers")],
        "the bottle released once the mug is rinsed": [
            ("(bottle@cold U mug@pers)", "(bottle@cold U mug@sink)")],
        "the bottle only has to be in the fridge at the start": [
            ("(bottle@cold U mug@pers)", "bottle@cold")],
        "the bottle kept until the serving after the rinse (not the mug's first visit)": [
            ("(bottle@cold U mug@pers)", "(bottle@cold U (mug@sink & (bottle@cold U mug@pers)))")],
        "the mug kept out of the sink until the spoon is out of it (not on the tray)": [
            ("(!mug@sink U spoon@tray)", "(!mug@sink U !spoon@sink) & F spoon@tray")],
    },
    "04-product-successors": {
        "the DFA reads the letter of the node left, not entered": [
            ("if labels.get(w[3][list(objects).index(ap.split(\"@\")[0])]) == ap.split(\"@\")[1])",
             "if labels.get(v[3][list(objects).index(ap.split(\"@\")[0])]) == ap.split(\"@\")[1])")],
        "the DFA never moves": [
            ("out.append((w, dfa.step(z, letter)))", "out.append((w, z))")],
        "the letter from location names, not labels": [
            ("if labels.get(w[3][list(objects).index(ap.split(\"@\")[0])]) == ap.split(\"@\")[1])",
             "if w[3][list(objects).index(ap.split(\"@\")[0])] == ap.split(\"@\")[1])")],
    },
    "04-search": {
        "breadth-first search (costs ignored)": None,  # BFS below
        "stops when a goal is first seen, not when it is settled": [
            ("        for nxt, step in successors(node):\n",
             "        for nxt, step in successors(node):\n"
             "            if is_goal(nxt) and nxt not in best:\n"
             "                parent[nxt] = node\n"
             "                path = [nxt]\n"
             "                while parent[path[-1]] is not None:\n"
             "                    path.append(parent[path[-1]])\n"
             "                return path[::-1], cost + step\n")],
        "the cost counts edges": [
            ("            return path[::-1], cost\n", "            return path[::-1], len(path) - 1\n")],
        "the path without its start": [
            ("            while parent[path[-1]] is not None:\n                path.append(parent[path[-1]])\n"
             "            return path[::-1], cost",
             "            while parent[path[-1]] is not None and parent[parent[path[-1]]] is not None:\n"
             "                path.append(parent[path[-1]])\n            return path[::-1], cost")],
    },
    "04-plan-extraction": {
        "off by one: the root left out": [
            ("    while parent[path[-1]] is not None:\n        path.append(parent[path[-1]])\n    return path[::-1]",
             "    while parent[path[-1]] is not None and parent[parent[path[-1]]] is not None:\n"
             "        path.append(parent[path[-1]])\n    return path[::-1]")],
        "the path not reversed (goal first)": [
            ("    return path[::-1]\n", "    return path\n")],
        "MOVE narrated from the new location": [
            ('return f"MOVE the empty gripper from {previous[1]} to {ee}"',
             'return f"MOVE the empty gripper from {ee} to {ee}"')],
        "PLACE narrates the (empty) held slot of the new node": [
            ('return f"PLACE {previous[2]} at {ee}"', 'return f"PLACE {held} at {ee}"')],
    },
    "04-heuristic": {
        "twice the DFA distance": [("        out.append(max(d, 0 if k == 0 else 1 + 3 * (k - 1)))", "        out.append(2 * d)")],
        "the first change counted three edges away too": [("1 + 3 * (k - 1)", "3 * k")],
        "the DFA distance alone": [("        out.append(max(d, 0 if k == 0 else 1 + 3 * (k - 1)))", "        out.append(d)")],
        "several objects moved in one change": [
            ("[1 + changes[dfa.step(z, m), m] for m in moved(l)]", "[1 + changes[dfa.step(z, m), m] for m in letters if m != l]")],
    },
    "05-plane-distance": {
        "the Jacobian's sign flipped": [
            ("return d, normal @ np.asarray(J_t, dtype=float)", "return d, -normal @ np.asarray(J_t, dtype=float)")],
        "the offset added, not subtracted": [
            ("d = float(normal @ np.asarray(p, dtype=float) - offset)", "d = float(normal @ np.asarray(p, dtype=float) + offset)")],
        "the distance unsigned": [
            ("d = float(normal @ np.asarray(p, dtype=float) - offset)", "d = abs(float(normal @ np.asarray(p, dtype=float) - offset))")],
    },
    "05-line-distance": {
        "the Jacobian without its factor 2": [
            ("return float(radial @ radial), 2.0 * radial @ np.asarray(J_t, dtype=float)",
             "return float(radial @ radial), radial @ np.asarray(J_t, dtype=float)")],
        "the distance not squared": [
            ("return float(radial @ radial), 2.0 * radial @ np.asarray(J_t, dtype=float)",
             "return float(np.sqrt(radial @ radial)), 2.0 * radial @ np.asarray(J_t, dtype=float)")],
        "the distance to the line's point, not to the line": [
            ("radial = r - l * (l @ r)", "radial = r")],
        "the Jacobian's sign flipped": [
            ("return float(radial @ radial), 2.0 * radial @ np.asarray(J_t, dtype=float)",
             "return float(radial @ radial), -2.0 * radial @ np.asarray(J_t, dtype=float)")],
    },
    "05-cylinder-switch": {
        "the two conditions swapped": [
            ("    if d_top < 0:\n        W[0], w[0] = -J_D, eta * (D - R2)\n    if D < R2:\n        W[1], w[1] = -J_top, eta * d_top",
             "    if D < R2:\n        W[0], w[0] = -J_D, eta * (D - R2)\n    if d_top < 0:\n        W[1], w[1] = -J_top, eta * d_top")],
        "non-strict switches (<= instead of <)": [
            ("    if d_top < 0:\n", "    if d_top <= 0:\n"), ("    if D < R2:\n", "    if D <= R2:\n")],
        "both rows always on": [
            ("    if d_top < 0:\n", "    if True:\n"), ("    if D < R2:\n", "    if True:\n")],
        "the rows' sign flipped": [
            ("W[0], w[0] = -J_D, eta * (D - R2)", "W[0], w[0] = J_D, eta * (D - R2)"),
            ("W[1], w[1] = -J_top, eta * d_top", "W[1], w[1] = J_top, eta * d_top")],
    },
    "05-sphere-row": {
        "the factor 2 of the squared distance forgotten": [("(-2.0 * r @ np.asarray(J_t", "(-r @ np.asarray(J_t")],
        "the safe distance forgotten": [("    safe = radius + d_safe\n", "    safe = radius\n")],
        "the row's sign flipped": [("(-2.0 * r @ np.asarray(J_t", "(2.0 * r @ np.asarray(J_t")],
        "the squared distance against the plain safe distance": [("eta * (r @ r - safe ** 2)", "eta * (r @ r - safe)")],
    },
    "06-assemble": {
        "the rows' sign flipped": [("return -normals @ J_t,", "return normals @ J_t,")],
        "the safe distance forgotten": [("eta * (normals @ p - offsets - d_safe)", "eta * (normals @ p - offsets)")],
        "the safe distance added": [("eta * (normals @ p - offsets - d_safe)", "eta * (normals @ p - offsets + d_safe)")],
        "eta forgotten": [("eta * (normals @ p - offsets - d_safe)", "(normals @ p - offsets - d_safe)")],
    },
    "06-qp": {
        "no velocity limits": [("constraints = [x <= qd_max, x >= -qd_max]", "constraints = []")],
        "no damping term": [("+ lam * cp.sum_squares(x)", "")],
        "the task error not scaled by eta": [("cp.sum_squares(J @ x + eta * np.asarray(x_tilde, dtype=float))",
                                              "cp.sum_squares(J @ x + np.asarray(x_tilde, dtype=float))")],
        "an infeasible problem answered with zeros": [
            ('        raise ValueError(f"eq. (2) not solved: {problem.status}")', "        return np.zeros(J.shape[1])")],
    },
    "06-link-shelf": {
        "only the link's far end": [("    for end in (link - 1, link):", "    for end in (link,):")],
        "only the link's near end": [("    for end in (link - 1, link):", "    for end in (link - 1,):")],
        "the end effector's Jacobian for every point": [
            ("J_t = arm.jacobian(q, point=p, link=link)[:3]", "J_t = arm.jacobian(q)[:3]")],
        "the safe distance forgotten": [
            ("w.append(eta * (normal @ p - offset - d_safe))", "w.append(eta * (normal @ p - offset))")],
        "the rows' sign flipped": [("W.append(-normal @ J_t)", "W.append(normal @ J_t)")],
    },
    "07-phases": {
        "a move to inter at the travel height": [
            ('return [("reach", "inter" if ee == "inter" else "travel")]', 'return [("reach", "travel")]')],
        "no way back up after GRASP or PLACE": [
            ('return [("reach", action.lower()), (gripper, None), ("reach", "travel")]',
             'return [("reach", action.lower()), (gripper, None)]')],
        "GRASP in four phases (over the object at the travel height first)": [
            ('return [("reach", action.lower()), (gripper, None), ("reach", "travel")]',
             'return ([("reach", "travel")] if action == "GRASP" else []) + [("reach", action.lower()), (gripper, None), '
             '("reach", "travel")]')],
        "close and open swapped": [('gripper = "close" if action == "GRASP" else "open"',
                                    'gripper = "open" if action == "GRASP" else "close"')],
        "bad input not refused": [
            ('    if action not in ("GRASP", "PLACE"):\n        raise ValueError(f"unknown action {action!r}")\n'
             '    if ee == "inter":\n        raise ValueError(f"{action} happens at a location, not at inter")\n', "")],
    },
    "07-place-spot": {
        "a grid of trial points (misses narrow slots)": [
            ("    xs = sorted({lo_x, *(b for _, b, _, _ in boxes)})\n    ys = sorted({lo_y, *(d for _, _, _, d in boxes)})",
             "    xs = [lo_x + (hi_x - lo_x) * k / 10 for k in range(11)]\n"
             "    ys = [lo_y + (hi_y - lo_y) * k / 10 for k in range(11)]")],
        "the footprint forgotten at the region's edges": [
            ("lo_x, hi_x, lo_y, hi_y = cx - hx + fx, cx + hx - fx, cy - hy + fy, cy + hy - fy",
             "lo_x, hi_x, lo_y, hi_y = cx - hx, cx + hx, cy - hy, cy + hy")],
        "the footprint forgotten around the others (only the centre kept out)": [
            ("boxes = [(x - fx - ox - margin, x + fx + ox + margin, y - fy - oy - margin, y + fy + oy + margin)",
             "boxes = [(x - ox - margin, x + ox + margin, y - oy - margin, y + oy + margin)")],
        "the margin forgotten": [
            ("boxes = [(x - fx - ox - margin, x + fx + ox + margin, y - fy - oy - margin, y + fy + oy + margin)",
             "boxes = [(x - fx - ox, x + fx + ox, y - fy - oy, y + fy + oy)")],
        "only the region's corners and centre tried": [
            ("    xs = sorted({lo_x, *(b for _, b, _, _ in boxes)})\n    ys = sorted({lo_y, *(d for _, _, _, d in boxes)})",
             "    xs = [lo_x, (lo_x + hi_x) / 2, hi_x]\n    ys = [lo_y, (lo_y + hi_y) / 2, hi_y]")],
    },
    "07-own-task": {
        "after read as 'at the same step or later'": [
            ('"E(salad@pers & X E(salad@pers & pen@pers))"', '"E(salad@pers & E(salad@pers & pen@pers))"')],
        "the salad forgotten once the pen comes": [
            ('"E(salad@pers & X E(salad@pers & pen@pers))"', '"E(salad@pers & X E pen@pers)"')],
        "both, in any order": [('"E(salad@pers & X E(salad@pers & pen@pers))"', '"E salad@pers & E pen@pers"')],
        "the pen at the very next step": [('"E(salad@pers & X E(salad@pers & pen@pers))"',
                                          '"E(salad@pers & X(salad@pers & pen@pers))"')],
        "the salad kept at the person all along": [('"E(salad@pers & X E(salad@pers & pen@pers))"',
                                                    '"E(salad@pers & X(salad@pers U (salad@pers & pen@pers)))"')],
    },
    "08-replan": {
        "'before' left at the initial state": [
            ("        before, after = after, dfa.step(after, letter)\n", "        after = dfa.step(after, letter)\n")],
        "the last letter read twice": [("    return before, after\n", "    return after, dfa.step(after, word[-1])\n")],
        "before and after swapped": [("    return before, after\n", "    return after, before\n")],
        "a stopped step with an empty hand at its location, a MOVE on its way too": [
            ('    if finished or (action in ("GRASP", "PLACE") and held is None):', "    if finished or held is None:")],
        "a stopped step always at inter, even with the hand over its location": [
            ('    if finished or (action in ("GRASP", "PLACE") and held is None):', "    if finished:")],
        "a MOVE node with an object in the hand": [
            ('    return ("HOLD", at, held, a) if held is not None else ("MOVE", at, None, a)',
             '    return ("MOVE", at, held, a)')],
        "an object in no region left out of the arrangement": [
            ("    a = tuple(arrangement[o] for o in objects)",
             "    a = tuple(arrangement[o] for o in objects if arrangement[o] is not None)")],
    },
}

#: wrong solutions written out whole (where one replacement would not say it plainly)
WHOLE = {
    ("04-search", "breadth-first search (costs ignored)"): '''from collections import deque


def shortest_path(start, successors, is_goal):
    parent, queue = {start: None}, deque([(start, 0)])
    while queue:
        node, cost = queue.popleft()
        if is_goal(node):
            path = [node]
            while parent[path[-1]] is not None:
                path.append(parent[path[-1]])
            return path[::-1], cost
        for nxt, step in successors(node):
            if nxt not in parent:
                parent[nxt] = node
                queue.append((nxt, cost + step))
    return None, None
''',
}

#: exercise id -> a cell that does no work: it must score 0
TRIVIAL = {
    "01-semantics": "def holds_at(formula, word, i):\n    return False\n",
    "01-specs": 'spec_a = spec_b = spec_c = spec_d = spec_e = "true"\n',
    "02-progression": "from labkit.ltl import TRUE\n\ndef progress_one(formula, letter):\n    return TRUE\n",
    "02-build": "def build_dfa(formula):\n    return None\n",
    "02-minimise": "def minimise(dfa):\n    return dfa\n",
    "03-validity": "def is_valid_node(node, objects, locations):\n    return True\n",
    "03-successors": "def node_successors(node, objects, locations):\n    return []\n",
    "03-labeling": ("def labeling_of(node, aps, objects, labels):\n    return set()\n\n\n"
                    "def letter_of(L):\n    return set()\n"),
    "03-task": 'breakfast_task = "true"\n',
    "04-product-successors": "def product_successors(p, dfa, objects, locations, labels):\n    return []\n",
    "04-search": "def shortest_path(start, successors, is_goal):\n    return None, None\n",
    "04-plan-extraction": ("def extract_path(parent, goal):\n    return [goal]\n\n\n"
                           "def narrate_step(previous, node):\n    return None\n"),
    "04-heuristic": "def better_heuristic(nodes, dfa, objects, labels):\n    return [0] * len(nodes)\n",
    "05-plane-distance": "def plane_distance_jacobian(p, J_t, normal, offset):\n    return None\n",
    "05-line-distance": "def line_distance_jacobian(p, J_t, point, direction):\n    return None\n",
    "05-cylinder-switch": ("import numpy as np\n\n\ndef cylinder_switch_rows(D, J_D, R2, d_top, J_top, eta):\n"
                           "    return np.zeros((2, len(J_D))), np.zeros(2)\n"),
    "05-sphere-row": ("import numpy as np\n\n\ndef sphere_rows(p, J_t, centre, radius, d_safe, eta):\n"
                      "    return np.zeros((0, np.shape(J_t)[1])), np.zeros(0)\n"),
    "06-assemble": "def assemble_plane_rows(p, J_t, planes, d_safe, eta):\n    return None\n",
    "06-qp": "import numpy as np\n\n\ndef solve_qp(J, x_tilde, W, w, eta, lam, qd_max):\n    return np.zeros(len(qd_max))\n",
    "06-link-shelf": ("import numpy as np\n\n\ndef link_shelf_rows(q, link, normal, offset, d_safe, eta):\n"
                      "    return np.zeros((0, 3)), np.zeros(0)\n"),
    "07-phases": "def step_phases(action, ee):\n    return None\n",
    "07-place-spot": "def place_spot(region, footprint, others, margin):\n    return None\n",
    "07-own-task": 'serve_then_pen = "true"\n',
    "08-replan": ("def observed_state(dfa, word):\n    return 0, 0\n\n\n"
                  "def replan_node(arrangement, held, action, ee, finished, objects):\n    return None\n"),
}


def wrong_source(exercise: str, mistake: str, reference: str) -> str:
    """The cell of ``mistake`` for ``exercise``: the reference cell with its replacements
    (each must occur once), or the whole cell of :data:`WHOLE`."""
    changes = WRONG[exercise][mistake]
    if changes is None:
        return WHOLE[(exercise, mistake)]
    source = reference
    for old, new in changes:
        if source.count(old) != 1:
            raise ValueError(f"{old!r} occurs {source.count(old)} times in the reference cell")
        source = source.replace(old, new)
    return source
