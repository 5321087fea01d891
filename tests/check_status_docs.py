#!/usr/bin/env python3
"""Every status a function can return is listed where it is declared (issue 17).

For every function of the library whose result carries a status enum (RESULT_ENUMS), the
enumerators it can produce must appear, by name, in the comment of its declaration in the
installed headers (include/vservo/**). Exit status 1 with one line per missing name:
  <header>:<line> <function>: returns <X> (<source>:<line>) but its comment does not list it

What "carries a status" means:
  * the return type is a result enum, or a result struct: a struct with a member of a result enum
    type (or a std::array / std::vector / std::optional of one, or a std::optional of a result
    struct), e.g. Projection (Visibility), PlanResult (PlanStatus), StopDecision, LoopResult;
    structs nested deeper (RunResult -> RunSummary, Frame -> Measurements) are not followed;
  * or a non-const reference parameter of a result-struct type (an output: Measurements& out).
What a function produces (its body, comments and strings removed):
  * every `Enum::X` of a relevant enum that is not compared (`== X`, `!= X`, `case X:`), i.e.
    returned, assigned, initialised or passed on: `return Enum::X`, `st = Enum::X`,
    `StopDecision{RunStatus::X, ...}`, `refuse(StepStatus::X)`;
  * every call of another function of vservo that produces a relevant enum, unless its result is
    compared on the spot (`if (f(...) != Ok)`): the callee's documented list when the callee is
    public (what a caller may rely on), its own produced set when it is internal (private
    methods, functions of src/ only), transitively. Calls are resolved by the class of the object
    (`robot_.send(...)`: the member `Robot& robot_` -> Robot::send) or of the calling method; a
    call to a status-producing name that cannot be resolved is reported.
The comment of a declaration: the `//` / `///` lines directly above it and a trailing `///<`;
when it has none, the comment above its class, else the header's opening comment. A comment
that says "header comment" (or "class comment") also takes that block in.
Interfaces: what an implementation in the installed headers produces must also be listed at the
interface's declaration (Robot::send lists what every shipped robot may return).

The parser is a set of regexes over this codebase's style. What it cannot read is in the
allow-lists below, each entry with its reason; nothing is skipped silently (a class name used
twice, a definition that matches no declaration, a public declaration without a parsed definition
and an unresolvable call are reported too).

Usage: check_status_docs.py [source root] [--list]   (--list: also print every checked function
with the statuses it produces)."""
import pathlib
import re
import sys

# The enums that are results (statuses of a function, a struct's status field).
RESULT_ENUMS = ["StepStatus", "RunStatus", "IkStatus", "FrameStatus", "FeatureStatus", "PlanStatus",
                "Visibility", "DepthEstimateStatus", "CornerStatus", "EdgeStatus", "I4rAssembly",
                "HexapodFkStatus", "HexapodReach"]

# Functions whose produced statuses cannot be read from their body, with the reason. Their
# declarations' comments are not checked (the reason says where the statuses are listed).
CANNOT_PARSE = {
    "PointIbvs::lastStatus": "returns the member status_ stored by step(): its comment points to step()",
    "PointAibvs::lastStatus": "returns the member status_ stored by step(): its comment points to step()",
    "LegEdgeIbvs::lastStatus": "returns the member status_ stored by step(): its comment points to step()",
    "HexapodLegIbvs::lastStatus": "returns the member status_ stored by step(): its comment points to step()",
    "Task::lastStatus": "returns the member status_ stored by step(): its comment points to step()",
    "Pbvs::lastStatus": "returns the member status_ stored by step(): its comment points to step()",
    "TwoHalfD::lastStatus": "returns the member status_ stored by step() and stepFromPose(): its comment points to them",
    "ArmJointLimitConstraint::lastStatus": "returns the member last_status_ stored by evaluate() "
                                           "(SerialArm::ikNearest with IkLimits::Ignore): its comment lists them",
    "MujocoArm::refuse": "private: returns its argument; the callers' arguments (refuse(StepStatus::X)) "
                         "are collected at the call",
    "LineTracker::status": "returns the member status_ set by initialise() and track(), whose comments say when it is not Ok",
    "DotTracker::status": "returns the member status_ set by initialise() and track(), whose comments say when it is not Ok",
    "CornerPointTracker::status": "returns the member status_ set by initialise() and track(), whose comments say when it is not Ok",
}

# Classes that may share a name across files, with the reason (their members produce no status).
SAME_NAME_CLASSES = {
    "Impl": "pimpl structs nested in VideoFileSource, LiveCameraSource and AprilTagDetector: they hold "
            "OpenCV / libapriltag objects and return no vservo status",
}

# Statuses the parser attributes to a function that it cannot produce, with the reason:
#   ("Class::function", "Enum::X"): "why it cannot be returned"          (none at present)
NOT_PRODUCED = {
}

# Calls the parser cannot resolve to one function (they then contribute nothing), with the reason:
#   ("Class::caller", "callee name"): "why"                               (none at present)
UNRESOLVED_CALLS = {
    ("VideoFileSource::grab", "grab"): "impl_->cap.grab() is OpenCV's VideoCapture::grab (a bool), not vservo's",
}

ARGS = [a for a in sys.argv[1:] if not a.startswith("--")]
LIST = "--list" in sys.argv  # also print every checked function with what it produces
ROOT = pathlib.Path(ARGS[0] if ARGS else ".")
KEYWORDS = {"return", "if", "else", "for", "while", "switch", "case", "new", "delete", "throw", "sizeof",
            "static_cast", "const_cast", "reinterpret_cast", "dynamic_cast", "decltype", "operator",
            "using", "typedef", "template", "typename", "co_return", "alignof", "noexcept", "requires"}
QUALS = re.compile(r"^\s*((const|override|final|noexcept|&|&&)\s*)*(->\s*[\w:<>,&*\s]+)?")


def strip(text):
    """Comments, string and character literals replaced by spaces (same length, same lines)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == '"' or c == "'":
            if c == "'" and i > 0 and (text[i - 1].isalnum()):  # digit separator 1'000
                out.append(c)
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (j - i - 1) + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    # Preprocessor lines (#include, #pragma, #if) are not C++ statements.
    return re.sub(r"(?m)^[ \t]*#.*$", lambda m: " " * len(m.group(0)), "".join(out))


def match_close(s, i, open_c, close_c):
    """Index of the bracket closing the one at s[i]."""
    depth = 0
    for j in range(i, len(s)):
        if s[j] == open_c:
            depth += 1
        elif s[j] == close_c:
            depth -= 1
            if depth == 0:
                return j
    return len(s) - 1


def split_top(s, sep=","):
    parts, depth, cur = [], 0, []
    for c in s:
        if c in "(<[{":
            depth += 1
        elif c in ")>]}":
            depth -= 1
        if c == sep and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(c)
    if "".join(cur).strip():
        parts.append("".join(cur))
    return parts


def base_type(t):
    """`const std::optional<vservo::StopDecision>&` -> StopDecision; template arguments dropped."""
    t = re.sub(r"\b(const|volatile|virtual|static|constexpr|inline|explicit|friend|struct|class|typename)\b", " ", t)
    t = t.replace("vservo::", "").replace("detail::", "").strip()
    m = re.match(r"std::(?:optional|unique_ptr|shared_ptr|reference_wrapper)\s*<(.*)>\s*[&*]*$", t, re.S)
    if m:
        t = m.group(1).strip()
    m = re.match(r"([A-Za-z_][\w:]*)\s*(<.*>)?\s*[&*]*\s*$", t, re.S)
    return m.group(1).split("::")[-1] if m else None


def param_type(p):
    """The type of one parameter: default value and name removed, spaces normalised."""
    p = p.split("=")[0].strip()
    m = re.fullmatch(r"(.*?[\w>&*\]])\s*\b([A-Za-z_]\w*)", p, re.S)
    if m and re.search(r"[\w>]", m.group(1)) and m.group(1).strip() not in ("const", "unsigned", "signed", "long"):
        p = m.group(1)
    return re.sub(r"\s+", " ", re.sub(r"\s*([&*<>,])\s*", r"\1", p)).strip()


def line_of(text, pos):
    return text.count("\n", 0, pos) + 1


class Func:
    def __init__(self, **kw):
        self.__dict__.update(kw)
        self.relevant = set()


class Scope:
    def __init__(self, kind, name, access, bases=()):
        self.kind, self.name, self.access, self.bases = kind, name, access, bases
        self.labels = []  # (position, access)


def parse_file(path):
    text = path.read_text()
    s = strip(text)
    rel = str(path.relative_to(ROOT))
    funcs, classes = [], []
    lines = text.splitlines()

    def comment_above(lineno):
        """The // lines directly above line `lineno` (1-based), as text."""
        out = []
        k = lineno - 2
        while k >= 0 and lines[k].strip().startswith("//") and not lines[k].strip().startswith("///<"):
            out.insert(0, lines[k].strip().lstrip("/"))
            k -= 1
        return "\n".join(out)

    def trailing(l0, l1):
        out = []
        for k in range(l0 - 1, min(l1, len(lines))):
            m = re.search(r"///<(.*)$", lines[k])
            if m:
                out.append(m.group(1))
        return "\n".join(out)

    # The file's opening comment.
    file_comment = []
    for ln in lines:
        if ln.strip().startswith("//"):
            file_comment.append(ln.strip().lstrip("/"))
        elif ln.strip():
            break
    file_comment = "\n".join(file_comment)

    def walk(lo, hi, scope_stack):
        i, stmt = lo, lo
        scope = scope_stack[-1]
        while i < hi:
            c = s[i]
            if c == "{":
                head = s[stmt:i]
                h = head.strip()
                if re.match(r"^(inline\s+)?namespace\b", h):
                    end = match_close(s, i, "{", "}")
                    nm = re.match(r"^(?:inline\s+)?namespace\s*([\w:]*)", h).group(1)
                    walk(i + 1, end, scope_stack + [Scope("namespace", nm, "public")])
                    i, stmt = end + 1, end + 1
                    continue
                m = re.search(r"(?:^|\s)(class|struct|union)\s+(?:\w+::)*(\w+)\s*(?:final\s*)?(?::(?!:)\s*([^{]*))?$", h, re.S)
                if m and not re.search(r"\benum\s+(class|struct)\s+\w+", h):
                    end = match_close(s, i, "{", "}")
                    bases = tuple(base_type(b.replace("public", "").replace("private", "").replace("protected", ""))
                                  for b in split_top(m.group(3) or ""))
                    sc = Scope("class", m.group(2), "public" if m.group(1) != "class" else "private",
                               tuple(b for b in bases if b))
                    head_line = line_of(s, stmt + len(head) - len(head.lstrip()))
                    classes.append(dict(name=m.group(2), kind=m.group(1), scope=sc, file=rel,
                                        comment=comment_above(head_line), body=s[i:end]))
                    walk(i + 1, end, scope_stack + [sc])
                    i = end + 1
                    stmt = i
                    continue
                if re.search(r"\benum\b", h) or scope.kind not in ("namespace", "class", "file"):
                    i = match_close(s, i, "{", "}") + 1
                    continue
                f = function_head(head, stmt)
                end = match_close(s, i, "{", "}")
                if f is not None:
                    f.update(body=s[i:end + 1], body_pos=i, definition=True)
                    if not f["ctor"]:
                        record(f, scope_stack)
                    i, stmt = end + 1, end + 1
                    continue
                i = end + 1  # an initialiser: part of the statement
                continue
            if c == "}":
                i += 1
                stmt = i
                continue
            if c == ";":
                head = s[stmt:i]
                if scope.kind in ("namespace", "class", "file"):
                    f = function_head(head, stmt)
                    if f is not None and not f["ctor"]:
                        f.update(body="", body_pos=i, definition=False)
                        record(f, scope_stack)
                i += 1
                stmt = i
                continue
            if c == ":" and scope.kind == "class":
                m = re.search(r"(public|private|protected)\s*$", s[stmt:i])
                if m and s[i + 1] != ":":
                    scope.labels.append((i, m.group(1)))
                    i += 1
                    stmt = i
                    continue
            if c == "(":  # skip parentheses (default arguments, initialiser lists)
                i = match_close(s, i, "(", ")") + 1
                continue
            i += 1

    def function_head(head, start):
        """A function declarator at namespace or class scope, or None."""
        h = head
        m = None
        for mm in re.finditer(r"(~?[A-Za-z_][\w]*(?:\s*::\s*~?[A-Za-z_]\w*)*)\s*\(", h):
            m = mm
            break
        if not m:
            return None
        pre = h[:m.start()]
        if "=" in pre or re.search(r"[;{}]", pre):
            return None
        name = re.sub(r"\s+", "", m.group(1))
        simple = name.split("::")[-1]
        if simple in KEYWORDS or simple.startswith("operator"):
            return None
        ret = re.sub(r"\b(template\s*<[^>]*>)", " ", pre)
        ret = re.sub(r"\[\[\w+\]\]", " ", ret)
        ret = re.sub(r"\b(explicit|virtual|inline|constexpr|static|friend)\b", " ", ret).strip()
        if ret and ret.split()[-1] in ("return", "else", "new", "case", "goto"):
            return None
        popen = m.end() - 1
        pclose = match_close(h, popen, "(", ")")
        params = h[popen + 1:pclose]
        rest = h[pclose + 1:]
        q = QUALS.match(rest)
        tail = rest[q.end():].strip()
        if tail and not re.fullmatch(r"=\s*(0|default|delete)", tail) and not tail.startswith(":"):
            return None
        if tail.startswith(":") and not re.search(r"[)}]\s*$", tail):
            return None  # a brace initialiser inside a constructor's initialiser list
        first = start + len(head) - len(head.lstrip())
        return dict(name=name, ret=ret, params=params, pos=first, line=line_of(s, first),
                    line_end=line_of(s, start + len(head)), is_override="override" in rest[:q.end()],
                    bodiless=bool(re.fullmatch(r"=\s*(0|default|delete)", tail)),
                    ctor=not ret or not re.search(r"[A-Za-z_]", ret))

    def record(f, scope_stack):
        classes_in = [x for x in scope_stack if x.kind == "class"]
        anon = any(x.kind == "namespace" and x.name == "" for x in scope_stack)
        detail = any(x.kind == "namespace" and "detail" in x.name for x in scope_stack)
        cls = classes_in[-1] if classes_in else None
        name = f["name"]
        if cls is not None and "::" not in name:
            name = cls.name + "::" + name
        access = "public"
        if cls is not None:
            access = cls.access
            for pos, acc in cls.labels:
                if pos < f["pos"]:
                    access = acc
        own = comment_above(f["line"])
        trail = trailing(f["line"], f["line_end"] + (f["body"].count("\n") if f["definition"] and cls else 0))
        funcs.append(Func(qname=name, simple=name.split("::")[-1], cls=(name.split("::")[-2] if "::" in name else None),
                          ret=f["ret"], params=f["params"], pos=f["pos"], line=f["line"], file=rel,
                          definition=f["definition"], body=f["body"], body_pos=f["body_pos"], text_s=s,
                          is_override=f["is_override"], bodiless=f["bodiless"], access=access,
                          internal=anon or detail, doc_own=(own + "\n" + trail).strip(),
                          scope_class=cls.name if cls else None,
                          outer=(classes_in[-2].name if len(classes_in) > 1 else
                                 (name.split("::")[-3] if name.count("::") >= 2 else None))))

    walk(0, len(s), [Scope("file", "", "public")])
    for f in funcs:
        f.file_comment = file_comment
    return funcs, classes


def main():
    files = sorted((ROOT / "include" / "vservo").rglob("*.hpp")) + sorted((ROOT / "src").rglob("*.[ch]pp"))
    funcs, classes = [], {}
    enums = {}
    dup = []
    for p in files:
        fs, cs = parse_file(p)
        funcs += fs
        for c in cs:
            if c["name"] in classes and classes[c["name"]]["body"] != c["body"] and c["name"] not in SAME_NAME_CLASSES:
                dup.append(f"{c['file']}: class {c['name']} has the name of another one in "
                           f"{classes[c['name']]['file']}: calls on its members cannot be resolved by name")
            classes.setdefault(c["name"], c)
        for m in re.finditer(r"enum\s+class\s+(\w+)\s*(?::\s*[\w:]+\s*)?\{([^}]*)\}", strip(p.read_text())):
            enums[m.group(1)] = [e.split("=")[0].strip() for e in m.group(2).split(",") if e.strip()]
    errors = list(dup)
    for e in RESULT_ENUMS:
        if e not in enums:
            errors.append(f"RESULT_ENUMS: {e} is not an enum class of vservo")
    for e in enums:
        if e.endswith("Status") and e not in RESULT_ENUMS:
            errors.append(f"enum class {e} looks like a status but is not in RESULT_ENUMS")

    # Result structs: a direct member of a result-enum type (or an optional of a result struct).
    carriers = {}
    for _ in range(2):
        for name, c in classes.items():
            if c["kind"] != "struct":
                continue
            found = set(carriers.get(name, set()))
            for m in re.finditer(r"(?:std::(array|vector|optional)\s*<\s*)?(?:vservo::)?(\w+)\s*(?:,\s*\d+\s*)?>?\s+\w+\s*(?:=[^;]*)?;",
                                 c["body"]):
                t = m.group(2)
                if t in RESULT_ENUMS:
                    found.add(t)
                elif m.group(1) == "optional" and t in carriers:
                    found |= carriers[t]
            if found:
                carriers[name] = found

    def relevant_of(f):
        rel = set()
        bt = base_type(f.ret)
        if bt in RESULT_ENUMS and not re.search(r"\bstd::(array|vector)\b", f.ret):
            rel.add(bt)
        elif bt in carriers:
            rel |= carriers[bt]
        for p in split_top(f.params):
            p = p.split("=")[0]
            m = re.fullmatch(r"\s*(?!const\b)([\w:<>]+)\s*&\s*(\w+)\s*", p)
            if m and base_type(m.group(1)) in carriers:
                rel |= carriers[base_type(m.group(1))]
        return rel

    for f in funcs:
        f.relevant = relevant_of(f)

    # Declarations (installed headers first) and definitions, grouped by qualified name.
    by_qname = {}
    for f in funcs:
        by_qname.setdefault(f.qname, []).append(f)

    def sig(f):
        return tuple(param_type(p) for p in split_top(f.params) if p.strip() and p.strip() != "void")

    def declaration_of(f):
        """The declaration a definition belongs to (itself if it is the declaration)."""
        if not f.definition:
            return f
        cands = [g for g in by_qname.get(f.qname, []) if g is not f and not g.definition]
        if f.cls is None:
            cands += [g for g in by_qname.get(f.qname, []) if g is not f and g.file.endswith(".hpp") and g.definition]
        if not cands:
            return f
        same = [g for g in cands if sig(g) == sig(f)]
        if same:
            return same[0]
        same = [g for g in cands if len(sig(g)) == len(sig(f))]
        return same[0] if len(same) == 1 else (cands[0] if len(cands) == 1 else None)

    def is_public(d):
        return d.file.startswith("include/") and d.access == "public" and not d.internal

    def doc_of(d):
        doc = d.doc_own
        cls = classes.get(d.scope_class) if d.scope_class else None
        if not doc:
            doc = (cls["comment"] if cls and cls["comment"] else "") or d.file_comment
        else:
            if "header comment" in doc:
                doc += "\n" + d.file_comment
            if "class comment" in doc and cls:
                doc += "\n" + cls["comment"]
        return doc

    def documented(d, enum):
        doc = doc_of(d)
        return {x for x in enums.get(enum, []) if re.search(r"(?<![\w:])" + re.escape(x) + r"\b", doc)}

    # Class members' types, for resolving obj.method().
    def member_types(cls_name):
        out = {}
        seen = set()
        while cls_name and cls_name not in seen:
            seen.add(cls_name)
            c = classes.get(cls_name)
            if not c:
                break
            for m in re.finditer(r"(?:^|[;{}\n])\s*(?:const\s+)?([\w:]+(?:\s*<[^;()]*?>)?)\s*[&*]?\s+(\w+_?)\s*(?:=[^;]*|\{[^;]*\})?;",
                                 c["body"]):
                if m.group(1) not in KEYWORDS:
                    out.setdefault(m.group(2), base_type(m.group(1)))
            cls_name = c["scope"].bases[0] if c["scope"].bases else None
        return out

    def local_type(text, obj):
        m = None
        for mm in re.finditer(r"(?:^|[;{}(,\n])\s*(?:const\s+)?([\w:]+(?:\s*<[^;()]*?>)?)\s*(?:const\s*)?[&*]?\s+(?:const\s+)?" + re.escape(obj)
                              + r"\s*(?:[=;({\[:,)])", text):
            m = mm
            if m.group(1) not in KEYWORDS and base_type(m.group(1)) is not None:
                return base_type(m.group(1))
        return None

    def lookup(cls_name, simple):
        seen = set()
        todo = [cls_name]
        while todo:
            c = todo.pop(0)
            if not c or c in seen:
                continue
            seen.add(c)
            if c + "::" + simple in by_qname:
                return by_qname[c + "::" + simple]
            if c in classes:
                todo += list(classes[c]["scope"].bases)
        return None

    producer_names = {f.simple for f in funcs if f.relevant}
    memo, busy = {}, set()
    unresolved = []

    def produced(f, want):
        """{(enum, X): (file, line, via)} that definition f produces for enums in want."""
        key = (id(f), frozenset(want))
        if key in memo:
            return memo[key]
        if id(f) in busy:
            return {}
        busy.add(id(f))
        out = {}
        body, s, base = f.body, f.text_s, f.body_pos
        rel_enums = want & f.relevant if f.relevant else want

        def compared(a, b):
            before = s[max(0, base + a - 12):base + a]
            after = s[base + b:base + b + 6]
            return (re.search(r"(==|!=)\s*\(?\s*$", before) or re.match(r"\s*(==|!=)", after)
                    or re.search(r"\bcase\s+$", before))

        for m in re.finditer(r"\b\w+(?:::\w+)+\b", body):
            parts = m.group(0).split("::")
            e, x = parts[-2], parts[-1]
            if e in rel_enums and x in enums[e] and not compared(m.start(), m.end()):
                out.setdefault((e, x), (f.file, line_of(s, base + m.start()), None))
        params_text = f.params
        for m in re.finditer(r"(?:((?:\w+\s*(?:\.|->)\s*)+)|(\w+)::|(?<![\w.>:]))(\w+)\s*\(", body):
            name = m.group(3)
            if name not in producer_names or name in KEYWORDS:
                continue
            close = match_close(body, m.end() - 1, "(", ")")
            if compared(m.start(), close + 1):
                continue
            chain, qual = m.group(1), m.group(2)
            targets = None
            if chain:
                objs = re.findall(r"\w+", chain)
                t = None
                for k, obj in enumerate(objs):
                    if k == 0:
                        t = f.cls if obj == "this" else (local_type(body[:m.start()], obj) or local_type(params_text, obj)
                                                         or member_types(f.cls).get(obj)
                                                         or (member_types(f.outer).get(obj) if f.outer else None))
                    else:
                        t = member_types(t).get(obj) if t else None
                targets = lookup(t, name) if t else None
                if t and targets is None:
                    continue  # a type of vservo without such a method, or a library type
            elif qual:
                targets = lookup(qual, name) or by_qname.get(qual + "::" + name)
                if qual not in classes and targets is None:
                    continue
            else:
                if local_type(body[:m.start()], name) or local_type(params_text, name):
                    continue  # a local variable called like a function (an Eigen vector's element)
                targets = (lookup(f.cls, name) if f.cls else None) or by_qname.get(name)
            where = f"{f.file}:{line_of(s, base + m.start())}"
            if not targets:
                if (f.qname, name) not in UNRESOLVED_CALLS:
                    unresolved.append(f"{where} {f.qname}: cannot resolve the call {m.group(0)}...) to a function "
                                      f"of vservo (add it to UNRESOLVED_CALLS with the reason)")
                continue
            for g in targets:
                if not (g.relevant & rel_enums) or g.qname in CANNOT_PARSE:
                    continue
                d = declaration_of(g) or g
                if is_public(d):
                    for e in g.relevant & rel_enums:
                        for x in documented(d, e):
                            out.setdefault((e, x), (f.file, line_of(s, base + m.start()), g.qname))
                else:
                    for defn in [h for h in by_qname.get(g.qname, []) if h.definition] or [g]:
                        for k, v in produced(defn, g.relevant & rel_enums).items():
                            out.setdefault(k, (v[0], v[1], g.qname + (" < " + v[2] if v[2] else "")))
        busy.discard(id(f))
        memo[key] = out
        return out

    # A public declaration that produces statuses must have a definition the parser found.
    defined = {id(declaration_of(g)) for g in funcs if g.definition and declaration_of(g) is not None}
    for f in funcs:
        if (not f.definition and not f.bodiless and f.relevant and is_public(f) and id(f) not in defined
                and f.qname not in CANNOT_PARSE):
            errors.append(f"{f.file}:{f.line} {f.qname}: no definition found (the parser missed it: add it to "
                          f"CANNOT_PARSE with the reason)")

    checked = 0
    reported = set()

    def report(d, f, k, src, what):
        line = f"{d.file}:{d.line} {d.qname}: {what} {k[1]} ({src[0]}:{src[1]}" + \
               (f", via {src[2]}" if src[2] else "") + ") but its comment does not list it"
        if line not in reported:
            reported.add(line)
            errors.append(line)

    defs = [f for f in funcs if f.definition and f.relevant]
    for f in defs:
        if f.qname in CANNOT_PARSE:
            continue
        d = declaration_of(f)
        if d is None:
            errors.append(f"{f.file}:{f.line} {f.qname}: cannot tell which of its declarations this definition is "
                          f"(the parameter types differ from every one)")
            continue
        prod = produced(f, f.relevant)
        prod = {k: v for k, v in prod.items() if (f.qname, k[0] + "::" + k[1]) not in NOT_PRODUCED}
        if not prod and base_type(f.ret) in RESULT_ENUMS:
            errors.append(f"{f.file}:{f.line} {f.qname}: returns a {base_type(f.ret)} but no status can be read "
                          f"from its body (add it to CANNOT_PARSE with the reason)")
            continue
        if not is_public(d):
            continue
        checked += 1
        if LIST:
            print(f"{d.file}:{d.line} {f.qname}: " +
                  ", ".join(f"{e}::{x}" for e, x in sorted(prod)))
        for k, src in sorted(prod.items()):
            if k[1] not in documented(d, k[0]):
                report(d, f, k, src, "returns")
        # The interface this method implements lists it too.
        if d.cls and (d.is_override or f.is_override):
            for b in (classes[d.cls]["scope"].bases if d.cls in classes else ()):
                base_decls = lookup(b, d.simple) or []
                for bd in base_decls:
                    bdd = declaration_of(bd)
                    if not is_public(bdd):
                        continue
                    for k, src in sorted(prod.items()):
                        if k[0] in bd.relevant and k[1] not in documented(bdd, k[0]):
                            line = (f"{bdd.file}:{bdd.line} {bdd.qname}: the implementation {f.qname} returns {k[1]} "
                                    f"({src[0]}:{src[1]}" + (f", via {src[2]}" if src[2] else "") +
                                    ") but the interface's comment does not list it")
                            if line not in reported:
                                reported.add(line)
                                errors.append(line)
    for name in list(CANNOT_PARSE) + [k[0] for k in NOT_PRODUCED] + [k[0] for k in UNRESOLVED_CALLS]:
        if name not in by_qname:
            errors.append(f"allow-list: {name} is not a function of vservo any more: remove the entry")
    errors += sorted(set(unresolved))
    for e in errors:
        print(e)
    print(f"check_status_docs: {checked} public functions producing statuses, {len(errors)} problems")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
