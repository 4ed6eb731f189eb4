"""Many seeds for one experiment (issue 14, section 4): parse `--seeds A..B`, run one seed at a time,
and write the per-seed table with the mean, the worst seed of every goal and how many seeds met
the goals.

An experiment script uses it like this:

    goals = [Goal("fraction_correct", ">=", 0.99), Goal("fraction_excluded", "<=", 0.10)]
    table = SeedTable("board", goals)
    for seed in seeds:                     # from parse_seeds(args.seeds)
        table.add(seed, run_one(seed))     # a dict of that seed's keys
    result = table.summary()               # the dict to write as JSON
    print(table.text())

The summary's keys:
  seeds                      the seeds run, in order
  per_seed                   one object per seed: {"seed": N, ...its keys}
  mean                       the mean over seeds of every numeric key (bools counted as 0/1)
  worst                      every goal key's worst value over the seeds
  worst_seed                 the seed where each goal key is worst
  goals                      [{"key", "op", "value", "worst", "worst_seed", "seeds_met"}]
  seeds_meeting_all_goals    how many seeds met every goal
  goals_met_on_worst_seed    true when every goal holds on its worst seed
and, so that a reader of the one-seed JSON finds its keys where they were, every goal key at the
top level holds its worst value."""
import math
import re

OPS = {
    ">=": lambda x, v: x >= v,
    "<=": lambda x, v: x <= v,
    "==": lambda x, v: x == v,
    ">": lambda x, v: x > v,
    "<": lambda x, v: x < v,
}


class SeedsError(ValueError):
    """A --seeds value that is not a list of seeds; the message says what was expected."""


def parse_seeds(text):
    """'1..10' -> [1..10]; '3' -> [3]; '1,4,7' and '1..3,8' too. Seeds are integers >= 0."""
    seeds = []
    for part in str(text).split(","):
        part = part.strip()
        m = re.fullmatch(r"(\d+)\s*\.\.\s*(\d+)", part)
        if m:
            a, b = int(m.group(1)), int(m.group(2))
            if b < a:
                raise SeedsError("--seeds %s: the range ends before it starts (write %d..%d)" % (text, b, a))
            seeds += range(a, b + 1)
        elif re.fullmatch(r"\d+", part):
            seeds.append(int(part))
        else:
            raise SeedsError("--seeds %r: expected seeds like 1..10, 7 or 1,4,7 (integers >= 0)" % text)
    if len(set(seeds)) != len(seeds):
        raise SeedsError("--seeds %s: a seed is listed twice" % text)
    return seeds


class Goal:
    """`key op value`, e.g. Goal("fraction_correct", ">=", 0.99). For ==, worst is the first miss."""

    def __init__(self, key, op, value):
        if op not in OPS:
            raise ValueError("goal %s: operator %r is not one of %s" % (key, op, ", ".join(OPS)))
        self.key, self.op, self.value = key, op, value

    def met(self, x):
        if x is None or (isinstance(x, float) and math.isnan(x)):
            return False
        return bool(OPS[self.op](x, self.value))

    def badness(self, x):
        """Larger is worse: how far x is on the wrong side (negative while met with margin)."""
        if x is None or (isinstance(x, float) and math.isnan(x)):
            return math.inf
        if self.op in (">=", ">"):
            return float(self.value) - float(x)
        if self.op in ("<=", "<"):
            return float(x) - float(self.value)
        return 0.0 if x == self.value else 1.0

    def describe(self):
        return "%s %s %s" % (self.key, self.op, self.value)


def _numeric(x):
    return isinstance(x, (int, float)) and not (isinstance(x, float) and math.isnan(x))


class SeedTable:
    def __init__(self, name, goals):
        self.name = name
        self.goals = list(goals)
        self.rows = []

    def add(self, seed, values):
        missing = [g.key for g in self.goals if g.key not in values]
        if missing:
            raise KeyError("%s seed %d: its result has no key %s" % (self.name, seed, ", ".join(missing)))
        row = {"seed": seed}
        row.update(values)
        self.rows.append(row)

    def summary(self):
        if not self.rows:
            raise ValueError("%s: no seed was run" % self.name)
        keys = []
        for row in self.rows:
            keys += [k for k in row if k != "seed" and k not in keys]
        mean = {}
        for k in keys:
            vals = [row.get(k) for row in self.rows]
            if all(_numeric(v) for v in vals):
                mean[k] = sum(float(v) for v in vals) / len(vals)
        worst, worst_seed, goals = {}, {}, []
        for g in self.goals:
            row = max(self.rows, key=lambda r: g.badness(r[g.key]))
            worst[g.key], worst_seed[g.key] = row[g.key], row["seed"]
            goals.append({"key": g.key, "op": g.op, "value": g.value, "worst": row[g.key],
                          "worst_seed": row["seed"], "seeds_met": sum(1 for r in self.rows if g.met(r[g.key]))})
        all_met = sum(1 for r in self.rows if all(g.met(r[g.key]) for g in self.goals))
        out = dict(worst)
        out.update({
            "seeds": [r["seed"] for r in self.rows],
            "per_seed": self.rows,
            "mean": mean,
            "worst": worst,
            "worst_seed": worst_seed,
            "goals": goals,
            "seeds_meeting_all_goals": all_met,
            "goals_met_on_worst_seed": all(g.met(worst[g.key]) for g in self.goals),
        })
        return out

    def text(self):
        """The per-seed table as text, the goal keys as columns, then the worst row and the verdict."""
        s = self.summary()
        cols = [g.key for g in self.goals]
        width = [max(len(c), 10) for c in cols]

        def fmt(v):
            if isinstance(v, bool):
                return "yes" if v else "no"
            if isinstance(v, float):
                return "%.4g" % v
            return str(v)
        lines = ["%-6s " % "seed" + " ".join(c.rjust(w) for c, w in zip(cols, width))]
        for r in self.rows:
            lines.append("%-6d " % r["seed"] + " ".join(fmt(r[c]).rjust(w) for c, w in zip(cols, width)))
        lines.append("%-6s " % "worst" + " ".join(fmt(s["worst"][c]).rjust(w) for c, w in zip(cols, width)))
        lines.append("%s: %d of %d seeds meet %s; on the worst seed the goals are %s" % (
            self.name, s["seeds_meeting_all_goals"], len(self.rows),
            " and ".join(g.describe() for g in self.goals), "met" if s["goals_met_on_worst_seed"] else "NOT met"))
        return "\n".join(lines)
