"""xacro -> URDF in-process, with ROS's own xacro (the PyPI package ``xacro``) and no ROS installation.

A ROBOT that is a ``.xacro`` file, or any file (standard input too) holding xacro directives, is expanded
here before the strict loader reads the result; everything after sees a plain URDF. ``$(find PKG)`` is
answered by :class:`screwcli.model.packages.Packages` (``--package NAME=DIR``, the nearest ``package.xml``,
``ROS_PACKAGE_PATH``, ``AMENT_PREFIX_PATH``), ``$(arg NAME)`` by ``args`` (``--xacro-arg NAME:=VALUE``).

Trust: a xacro file is a program. ``${...}`` are Python expressions that xacro evaluates (without builtins,
but with ``load_yaml``, ``math`` and friends), as in ROS: expand only files you would run. What stays
guaranteed: every file read (the main one and each include or YAML file) is a regular file of at most
:data:`MAX_BYTES` (the loader's limit), without a DTD or entities (refused before xacro sees it); the
expanded document is at most that size too; nothing is fetched from the network and nothing is written.

Errors (a missing macro, an undefined property, a missing include, a ``$(find)`` of an unknown package, bad
XML) are one :class:`XacroError` line naming the file and the line of the element being expanded, e.g.
``arm.xacro:12: unknown macro name: xacro:wheel``. xacro keeps no line numbers of its own; here every
element parsed (and every copy xacro makes of one, when it expands a macro) remembers its file and line.

The xacro module keeps its state in globals, so expansions run one at a time (a lock).
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import re
import stat
import threading
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from .._deferred import deferred
from ..errors import ScrewError
from .packages import Packages

MAX_BYTES = 64 * 1024 * 1024  # each file read, and the expansion: source.MAX_BYTES (source imports this module)

etree = deferred("lxml.etree")

DIRECTIVES = ("macro", "include", "property", "arg", "if", "unless", "insert_block", "call", "element", "attribute")
_DIRECTIVE = re.compile(rb"<\s*xacro:(" + b"|".join(d.encode() for d in DIRECTIVES) + rb")\b")
_lock = threading.Lock()


class XacroError(ScrewError):
    """An expansion that failed: one line, ``FILE:LINE: what``."""

    code = "xacro_error"


@dataclass(frozen=True)
class Settings:
    """What an expansion is given: ``args`` (``NAME -> VALUE``) and package ``overrides`` (``NAME -> DIR``)."""

    args: tuple[tuple[str, str], ...] = ()
    packages: tuple[tuple[str, Path], ...] = ()


_settings: contextvars.ContextVar[Settings | None] = contextvars.ContextVar("screw_xacro_settings", default=None)


@contextlib.contextmanager
def settings(args: Mapping[str, str] | Iterable[tuple[str, str]] = (),
             packages: Mapping[str, os.PathLike | str] | Iterable[tuple[str, os.PathLike | str]] = ()):
    """Within the block, every xacro expansion (``screwcli.load`` of a xacro file, ...) uses these.

    Example:
        >>> with settings(args={"prefix": "left_"}):
        ...     current().args
        (('prefix', 'left_'),)
    """
    a = tuple(args.items() if isinstance(args, Mapping) else args)
    p = tuple((name, Path(path)) for name, path in (packages.items() if isinstance(packages, Mapping) else packages))
    token = _settings.set(Settings(tuple((str(k), str(v)) for k, v in a), p))
    try:
        yield
    finally:
        _settings.reset(token)


def current() -> Settings:
    """The settings of the innermost :func:`settings` block (none: no args, no overrides)."""
    return _settings.get() or Settings()


def parse_arg(text: str) -> tuple[str, str]:
    """``"NAME:=VALUE"`` (xacro's own syntax, as on its command line) -> ``(NAME, VALUE)``.

    Example:
        >>> parse_arg("prefix:=left_")
        ('prefix', 'left_')
    """
    name, sep, value = text.partition(":=")
    if not sep or not name.strip():
        raise ScrewError(f"xacro_arg={text!r} is not NAME:=VALUE (xacro's syntax, e.g. prefix:=left_)",
                         param="xacro_arg")
    return name.strip(), value


def wanted(data: bytes, path: str | None) -> bool:
    """Whether ``data`` is to be expanded: a ``.xacro`` file name, or a xacro directive in it
    (``<xacro:property>``, ``<xacro:macro>``, ``<xacro:include>``, ...; see :data:`DIRECTIVES`).

    A call of a macro defined nowhere (``<xacro:grey/>`` left in a URDF) is not a reason: xacro would refuse
    it, and the loader ignores it with a warning (``xacro_leftover``), as Pinocchio does.
    """
    if path is not None and str(path).lower().endswith(".xacro"):
        return True
    return _DIRECTIVE.search(data) is not None


def stray(data: bytes) -> str | None:
    """The first xacro element of ``data`` with its line (``"<xacro:property> at line 3"``), for the warning
    that a file not named ``.xacro`` held xacro; None when it holds none."""
    m = _DIRECTIVE.search(data)
    if m is None:
        return None
    tag = re.match(rb"<\s*(xacro:[A-Za-z_][\w.\-]*)", data[m.start():])
    assert tag is not None  # _DIRECTIVE matched there
    line = data.count(b"\n", 0, m.start()) + 1
    return f"<{tag.group(1).decode()}> at line {line}"


# ---------------------------------------------------------------------------------------------- reading
def _check_xml(data: bytes, label: str) -> None:
    """Refuse a DTD or entities (the loader's guarantee) before xacro's parser sees ``data``."""
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False,
                             recover=True)
    try:
        root = etree.fromstring(data, parser)
    except (etree.XMLSyntaxError, ValueError):
        return  # xacro's own parser says what is wrong, with its line
    info = root.getroottree().docinfo if root is not None else None
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data or (info is not None and (info.doctype or info.internalDTD)):
        raise XacroError(f"{label}: declares a DOCTYPE or entities; a robot description needs neither, and they "
                         "are refused (unsafe)")


def _read_file(path: str, label: str) -> bytes:
    st = os.stat(path)  # an OSError: the caller makes it xacro's "No such file" error
    if not stat.S_ISREG(st.st_mode):
        raise XacroError(f"{label}: not a regular file")
    if st.st_size > MAX_BYTES:
        raise XacroError(f"{label}: {st.st_size} bytes is larger than {MAX_BYTES >> 20} MiB")
    with open(path, "rb") as f:
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise XacroError(f"{label}: larger than {MAX_BYTES >> 20} MiB")
    return data


@dataclass
class _Run:
    """One expansion: where each element came from, and what is being expanded now."""

    where: dict[int, tuple[str, int]] = field(default_factory=dict)
    keep: list = field(default_factory=list)  # the nodes of ``where`` (ids stay unique while they live)
    current: list = field(default_factory=list)  # the element being expanded (innermost last)
    macros: list = field(default_factory=list)  # the macro calls being expanded (innermost last)
    warnings: list[str] = field(default_factory=list)
    failed_at: tuple | None = None

    def note(self, node, where):
        self.where[id(node)] = where
        self.keep.append(node)

    def location(self, node):
        while node is not None:
            if id(node) in self.where:
                return self.where[id(node)]
            node = getattr(node, "parentNode", None)
        return None


def _builder_class(run: _Run, label: str):
    from xml.dom import expatbuilder

    class LineBuilder(expatbuilder.ExpatBuilderNS):
        def start_element_handler(self, name, attributes):
            super().start_element_handler(name, attributes)
            run.note(self.curNode, (label, self.getParser().CurrentLineNumber))

    return LineBuilder


def _parse(run: _Run, data: bytes, label: str):
    import xml.parsers.expat

    _check_xml(data, label)
    builder = _builder_class(run, label)()
    try:
        return builder.parseString(data)
    except xml.parsers.expat.ExpatError as e:
        errors = xml.parsers.expat.errors
        hint = (' (is the xacro namespace declared: xmlns:xacro="http://www.ros.org/wiki/xacro"?)'
                if e.code == errors.codes.get(errors.XML_ERROR_UNBOUND_PREFIX) else "")
        raise XacroError(f"{label}:{e.lineno}: not well-formed XML: {errors.messages[e.code]}{hint}") from None


# ---------------------------------------------------------------------------------------------- expanding
def expand(data: bytes, label: str, path: str | None = None, *, args: Mapping[str, str] | None = None,
           packages: Packages | None = None) -> bytes:
    """The URDF that xacro makes of ``data`` (read from ``path``, shown as ``label``), as UTF-8 bytes
    (:func:`expand_mapped` without the lines)."""
    return expand_mapped(data, label, path, args=args, packages=packages)[0]


def expand_mapped(data: bytes, label: str, path: str | None = None, *, args: Mapping[str, str] | None = None,
                  packages: Packages | None = None) -> tuple[bytes, dict[int, tuple[str, int]]]:
    """The URDF that xacro makes of ``data`` (read from ``path``, shown as ``label``), as UTF-8 bytes, and where
    its elements came from: ``{line of the expansion: (file, line)}`` for each element that starts a line of the
    expansion and was written in a file (``label``, or an included file as xacro names it), a macro's copies
    at the line of the macro's element. An element xacro makes itself (``<xacro:element>``) has no entry.

    Args:
        args: ``$(arg NAME)`` values (default: :func:`settings`' ``args``).
        packages: where ``$(find PKG)`` looks (default: :func:`settings`' overrides, then the environment,
            the nearest ``package.xml`` above ``path`` and the packages screw knows).

    Raises:
        XacroError: one line naming the file and line, for every failure of the expansion.
    """
    import xacro
    from xacro import substitution_args

    conf = current()
    if args is None:
        args = dict(conf.args)
    if packages is None:
        packages = Packages(conf.packages, anchor=path)
    run = _Run()
    base_dir = os.path.dirname(os.path.abspath(path)) if path else os.getcwd()

    def parse(inp, filename=None):
        if inp is not None and not isinstance(inp, (str, bytes)):
            return inp  # a DOM already
        if inp is not None:
            return _parse(run, inp.encode() if isinstance(inp, str) else inp, label)
        full = os.path.join(xacro.root_dir, filename)
        try:
            text = _read_file(full, filename)
        except OSError as e:
            xacro.filestack.pop()  # as xacro's own parse: the include's file is not "in" the error
            raise xacro.XacroException(f"{e.strerror}: {filename}", exc=e) from None
        return _parse(run, text, filename)

    def find(pkg):
        return str(packages.find(pkg))

    original_load_yaml = xacro.load_yaml

    def load_yaml(filename):
        full = os.path.join(xacro.root_dir, xacro.abs_filename_spec(filename))
        _read_file(full, filename)  # a regular file within the size limit, or an error
        return original_load_yaml(filename)

    def tracked(fn, is_macro=False):
        def wrapper(node, *rest, **kw):
            run.current.append(node)
            if is_macro:
                run.macros.append(node)
            try:
                result = fn(node, *rest, **kw)
            except BaseException:
                if run.failed_at is None:
                    run.failed_at = (list(run.current), list(run.macros))
                raise
            run.current.pop()
            if is_macro:
                run.macros.pop()
            return result

        return wrapper

    import xml.dom.minidom as minidom

    original_clone = minidom._clone_node  # type: ignore[attr-defined]  # private: typeshed does not list it

    def clone(node, deep, owner):
        copy = original_clone(node, deep, owner)
        where = run.where.get(id(node))
        if where is not None:
            run.note(copy, where)
        return copy

    patches = {
        (xacro, "parse"): parse,
        (xacro, "load_yaml"): load_yaml,
        (xacro, "eval_all"): tracked(xacro.eval_all),
        (xacro, "handle_macro_call"): tracked(xacro.handle_macro_call, is_macro=True),
        (xacro, "grab_property"): tracked(xacro.grab_property),
        (xacro, "grab_macro"): tracked(xacro.grab_macro),
        (xacro, "process_include"): tracked(xacro.process_include),
        (xacro, "check_attrs"): tracked(xacro.check_attrs),
        (xacro, "warning"): lambda *a, **k: run.warnings.append(" ".join(str(x) for x in a)),
        (xacro, "message"): lambda *a, **k: None,
        (xacro, "error"): lambda *a, **k: None,
        (xacro, "print_location"): lambda *a, **k: None,
        (xacro, "root_dir"): base_dir if path is None else os.curdir,
        (substitution_args, "_eval_find"): find,
        (minidom, "_clone_node"): clone,
    }
    with _lock:
        saved = {key: getattr(*key) for key in patches}
        try:
            for (module, name), value in patches.items():
                setattr(module, name, value)
            main = os.path.abspath(path) if path else None
            xacro.init_stacks(main)
            del xacro.all_includes[:]
            doc = _parse(run, data, label)
            xacro.process_doc(doc, mappings=dict(args), verbosity=0)
            origins = _origins(run, doc)
            _banner(doc, label)
            out = doc.toprettyxml(indent="  ", encoding="utf-8")  # as `xacro FILE > robot.urdf` writes it
        except XacroError:
            raise
        except RecursionError:
            raise XacroError(f"{_where(run, label)}: macros nest too deeply (a macro that calls itself?)") from None
        except MemoryError:
            raise XacroError(f"{label}: the expansion does not fit in memory") from None
        except Exception as e:
            raise XacroError(f"{_where(run, label)}: {_message(e, label)}") from None
        finally:
            for (module, name), value in saved.items():
                setattr(module, name, value)
            xacro.substitution_args_context["arg"] = {}
    if len(out) > MAX_BYTES:
        raise XacroError(f"{label}: expands to {len(out)} bytes, more than {MAX_BYTES >> 20} MiB")
    for w in run.warnings:
        import warnings

        warnings.warn(f"{label}: xacro: {_one_line(w)}", stacklevel=2)
    return out, _line_map(out, origins)


def _banner(doc, label: str) -> None:
    """The four comment lines xacro's own command puts first, so that the expansion's lines are those of
    ``xacro FILE > robot.urdf`` (a finding's line in the expanded document is found there)."""
    import xml.dom.minidom as minidom

    rule = f" {'=' * 83} "
    name = re.sub(r"-+", "-", str(label))  # "--" may not be in a comment
    first = doc.firstChild
    for text in (rule, f" |    This document was autogenerated by xacro from {name:<30} | ",
                 f" |    EDITING THIS FILE BY HAND IS NOT RECOMMENDED  {'':<30} | ", rule):
        doc.insertBefore(minidom.Comment(text), first)


def _origins(run: _Run, doc) -> list:
    """``(file, line)`` of each element of ``doc``, in document order (None for one xacro made itself)."""
    out, stack = [], [doc.documentElement]
    while stack:
        node = stack.pop()
        out.append(run.where.get(id(node)))
        stack.extend(reversed([c for c in node.childNodes if c.nodeType == c.ELEMENT_NODE]))
    return out


def _line_map(out: bytes, origins: list) -> dict[int, tuple[str, int]]:
    """``{line of the expansion: (file, line)}``: the expansion's elements (parsed back, in document order, as
    toprettyxml wrote them) paired with ``origins``; empty if they do not pair up."""
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        root = etree.fromstring(out, parser)
    except (etree.XMLSyntaxError, ValueError):
        return {}  # the loader says what is wrong
    lines = [el.sourceline for el in root.iter() if isinstance(el.tag, str)]
    if len(lines) != len(origins):
        return {}
    found: dict[int, tuple[str, int]] = {}
    for line, origin in zip(lines, origins, strict=True):
        if line is not None and origin is not None:
            found.setdefault(line, origin)
    return found


def _where(run: _Run, label: str) -> str:
    """``FILE:LINE`` of the innermost element being expanded when it failed (``FILE`` alone if unknown)."""
    current, macros = run.failed_at or ([], [])
    for node in reversed(current):
        loc = run.location(node)
        if loc is not None:
            where = f"{loc[0]}:{loc[1]}"
            calls = [n.tagName for n in macros if getattr(n, "tagName", None)]
            return where + (f" (in {calls[-1]})" if calls and calls[-1] != getattr(current[-1], "tagName", "")
                            else "")
    return label


def _message(e: Exception, label: str) -> str:
    """xacro's message, without the wrapped exception's repetition; ``name 'w'`` of xacro's NameErrors said as
    ``property 'w'``."""
    exc = getattr(e, "exc", None)
    if isinstance(e, ScrewError) or isinstance(exc, ScrewError):
        text = str(exc if isinstance(exc, ScrewError) else e)
    elif isinstance(exc, OSError) and e.args and e.args[0]:
        text = str(e.args[0])
    else:
        text = str(e) or type(e).__name__
        if re.match(r"name '[^']*' is not defined", text):
            text = "property " + text[len("name "):]
    return _one_line(text)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


__all__ = ["XacroError", "Settings", "settings", "current", "parse_arg", "wanted", "stray", "expand", "expand_mapped"]
