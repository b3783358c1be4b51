"""Writes the type stub of the compiled module (`_pickplan.pyi`) and `py.typed` from the
signatures pybind11 records in each docstring.

    /usr/bin/python3 stubgen.py PACKAGE_DIR

PACKAGE_DIR holds the built `pickplan` package (its parent goes on sys.path).
"""
import importlib
import inspect
import pathlib
import re
import sys

TYPING = {"Optional", "List", "Dict", "Tuple", "Union", "Callable", "Any", "Sequence", "Iterable"}


def replace_balanced(sig, start, replacement):
    """Replaces every `start` ... its matching closing bracket with `replacement`."""
    out, i = "", 0
    while True:
        j = sig.find(start, i)
        if j < 0:
            return out + sig[i:]
        depth, k = 0, j + len(start) - 1
        while k < len(sig):
            depth += sig[k] in "[(" 
            depth -= sig[k] in "])"
            if depth == 0:
                break
            k += 1
        out += sig[i:j] + replacement
        i = k + 1


def clean(sig):
    """A pybind11 signature as Python type syntax."""
    sig = sig.replace("pickplan._pickplan.", "")
    sig = replace_balanced(sig, "numpy.ndarray[", "numpy.ndarray")
    sig = replace_balanced(sig, "array(", "...")
    sig = re.sub(r"\bhandle\b", "Any", sig)
    sig = re.sub(r"<[^<>]* object at 0x[0-9a-f]+>", "...", sig)
    sig = re.sub(r"= <[^>]*>", "= ...", sig)
    sig = re.sub(r"= (inf|nan|-inf)\b", "= ...", sig)
    return sig


def full_signature(doc, start):
    """The signature that begins at doc[start] (`name(`), across lines (a multi-line default)."""
    depth, k = 0, doc.index("(", start)
    while k < len(doc):
        depth += doc[k] in "[("
        depth -= doc[k] in "])"
        if depth == 0:
            break
        k += 1
    end = doc.find("\n", k)
    end = end if end >= 0 else len(doc)
    return re.sub(r"\s*\n\s*", " ", doc[start:end]), end


def signatures(obj, name):
    doc = inspect.getdoc(obj) or ""
    out = []
    if doc.startswith(f"{name}("):
        out.append(full_signature(doc, 0)[0])
    overloads = [full_signature(doc, m.end())[0]
                 for m in re.finditer(r"^\d+\. (?=" + re.escape(name) + r"\()", doc, re.M)]
    if overloads:  # pybind11's first line is then the catch-all name(*args, **kwargs)
        out = overloads
    return [clean(s) for s in out]


def summary(obj, name):
    """The first line of the docstring after the signature."""
    doc = inspect.getdoc(obj) or ""
    rest = full_signature(doc, 0)[1] if doc.startswith(f"{name}(") else 0
    for line in doc[rest:].splitlines():
        line = line.strip()
        if line and not re.match(r"^\d+\. ", line) and line != "Overloaded function.":
            return line.replace('"""', "'").replace("\\", "\\\\")
    return ""


def emit_function(out, obj, name, indent=""):
    sigs = signatures(obj, name)
    if not sigs:
        out.append(f"{indent}def {name}(*args: Any, **kwargs: Any) -> Any: ...")
        return
    for s in sigs:
        if len(sigs) > 1:
            out.append(f"{indent}@overload")
        text = summary(obj, name)
        doc = f'\n{indent}    """{text}"""' if text and len(sigs) == 1 else ""
        body = f"{doc}\n{indent}    ..." if doc else " ..."
        out.append(f"{indent}def {s}:{body}")


def emit_class(out, cls, name):
    if issubclass(cls, BaseException):
        base = cls.__mro__[1].__name__
        out.append(f"class {name}({base}): ...")
        return
    out.append(f"class {name}:")
    text = (inspect.getdoc(cls) or "").splitlines()
    if text:
        out.append(f'    """{text[0].strip()}"""')
    for attr, value in sorted(cls.__dict__.items()):
        if attr.startswith("__") and attr not in ("__init__", "__call__", "__len__", "__getitem__"):
            continue
        if isinstance(value, property):
            sig = signatures(value.fget, "") if value.fget else []
            m = re.search(r"-> (.+)$", (inspect.getdoc(value.fget) or "").splitlines()[0]) if value.fget else None
            typ = clean(m.group(1)) if m else "Any"
            out.append(f"    {attr}: {typ}")
        elif isinstance(value, staticmethod) or type(value).__name__ == "builtin_function_or_method":
            out.append("    @staticmethod")
            emit_function(out, getattr(cls, attr), attr, "    ")
        elif callable(value):
            emit_function(out, value, attr, "    ")
    if len(out) and out[-1] == f"class {name}:":
        out.append("    ...")


def main():
    package_dir = pathlib.Path(sys.argv[1]).resolve()
    sys.path.insert(0, str(package_dir.parent))
    mod = importlib.import_module("pickplan._pickplan")
    out = ['"""Type stub of pickplan\'s compiled module, generated from its signatures (python/tools/stubgen.py)."""',
           "from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union, overload",
           "",
           "import numpy",
           ""]
    names = sorted(n for n in dir(mod) if not n.startswith("_"))
    classes = [n for n in names if inspect.isclass(getattr(mod, n))]
    for n in classes:  # exceptions and classes first: functions name them
        emit_class(out, getattr(mod, n), n)
        out.append("")
    for n in names:
        obj = getattr(mod, n)
        if n in classes:
            continue
        if callable(obj):
            emit_function(out, obj, n)
        else:
            out.append(f"{n}: {type(obj).__name__}")
    text = "\n".join(out) + "\n"
    compile(text, "_pickplan.pyi", "exec")  # a stub that does not parse is a build error
    (package_dir / "_pickplan.pyi").write_text(text)
    (package_dir / "py.typed").write_text("")


if __name__ == "__main__":
    main()
