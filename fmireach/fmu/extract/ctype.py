"""C types as the interpreter needs them: integer or floating, pointers, arrays, structs, sizes.

Types are small tuples: ``("int", size)``, ``("float", size)``, ``("ptr", T)``,
``("array", T, n)`` (``n`` None when unknown), ``("struct", name)``,
``("func",)`` and ``("void",)``. They decide integer versus real arithmetic,
conversions on stores and casts, array decay and ``sizeof``.
"""

from __future__ import annotations

from pycparser import c_ast

INT = ("int", 4)
LONG = ("int", 8)
DOUBLE = ("float", 8)
VOID = ("void",)

_INT_SIZES = {"char": 1, "_Bool": 1, "short": 2, "int": 4, "long": 8, "signed": 4, "unsigned": 4}


class TypeTable:
    """Typedefs and struct definitions of a program; resolves pycparser type nodes to type tuples."""

    def __init__(self, typedefs: dict[str, c_ast.Node], structs: dict[str, c_ast.Node]):
        self.typedefs = typedefs
        self.structs = structs
        self._fields: dict[str, dict[str, tuple]] = {}
        self._anonymous: dict[str, c_ast.Node] = {}
        #: Evaluates an array dimension expression to an int; set by the interpreter.
        self.dims = None

    def resolve(self, node: c_ast.Node, dims: object = None) -> tuple:
        """Return the type tuple of a pycparser type node; ``dims`` evaluates array sizes."""
        dims = dims or self.dims
        if isinstance(node, c_ast.Typename):
            return self.resolve(node.type, dims)
        if isinstance(node, c_ast.Decl):
            return self.resolve(node.type, dims)
        if isinstance(node, c_ast.TypeDecl):
            return self.resolve(node.type, dims)
        if isinstance(node, c_ast.PtrDecl):
            return ("ptr", self.resolve(node.type, dims))
        if isinstance(node, c_ast.ArrayDecl):
            n = dims(node.dim) if (dims is not None and node.dim is not None) else None
            return ("array", self.resolve(node.type, dims), n)
        if isinstance(node, c_ast.FuncDecl):
            return ("func",)
        if isinstance(node, (c_ast.Struct, c_ast.Union)):
            return ("struct", self._struct_key(node))
        if isinstance(node, c_ast.Enum):
            return INT
        if isinstance(node, c_ast.IdentifierType):
            return self._basic(node.names, dims)
        return VOID

    def _struct_key(self, node: c_ast.Node) -> str:
        if node.name:
            if node.decls is not None and node.name not in self.structs:
                self.structs[node.name] = node
            return node.name
        key = f"<anonymous {id(node)}>"
        self._anonymous[key] = node
        return key

    def _basic(self, names: list[str], dims: object) -> tuple:
        if len(names) == 1 and names[0] in self.typedefs:
            return self.resolve(self.typedefs[names[0]], dims)
        if "double" in names:
            return ("float", 16 if "long" in names else 8)
        if "float" in names:
            return ("float", 4)
        if names == ["void"]:
            return VOID
        size = max((_INT_SIZES.get(n, 4) for n in names), default=4)
        return ("int", size)

    def fields(self, key: str) -> dict[str, tuple]:
        """Return the member types of struct ``key`` by name (empty for an incomplete struct)."""
        if key not in self._fields:
            node = self.structs.get(key) or self._anonymous.get(key)
            members: dict[str, tuple] = {}
            self._fields[key] = members
            for decl in (node.decls or []) if node is not None else []:
                if decl.name is not None:
                    members[decl.name] = self.resolve(decl.type)
                elif isinstance(decl.type, c_ast.TypeDecl) or isinstance(decl.type, (c_ast.Struct, c_ast.Union)):
                    inner = self.resolve(decl.type)
                    if inner[0] == "struct":
                        members.update(self.fields(inner[1]))
        return self._fields[key]

    def field(self, t: tuple | None, name: str) -> tuple | None:
        """Return the type of member ``name`` of struct type ``t`` (None when unknown)."""
        if t is None or t[0] != "struct":
            return None
        return self.fields(t[1]).get(name)

    def sizeof(self, t: tuple | None) -> int:
        """Return the size in bytes of ``t`` under LP64 (natural alignment)."""
        if t is None:
            return 8
        kind = t[0]
        if kind in ("int", "float"):
            return t[1]
        if kind in ("ptr", "func"):
            return 8
        if kind == "array":
            return self.sizeof(t[1]) * (t[2] if t[2] is not None else 1)
        if kind == "struct":
            size, align = 0, 1
            for member in self.fields(t[1]).values():
                a = min(self._align(member), 8)
                size = -(-size // a) * a + self.sizeof(member)
                align = max(align, a)
            return -(-size // align) * align
        return 1

    def _align(self, t: tuple) -> int:
        if t[0] == "array":
            return self._align(t[1])
        if t[0] == "struct":
            return max((self._align(m) for m in self.fields(t[1]).values()), default=1)
        return self.sizeof(t)


def element(t: tuple | None) -> tuple | None:
    """Return the element type of an array or pointer type, else None."""
    if t is not None and t[0] in ("array", "ptr"):
        return t[1]
    return None


def is_float(t: tuple | None) -> bool:
    """Return whether ``t`` is a floating type."""
    return t is not None and t[0] == "float"


def is_int(t: tuple | None) -> bool:
    """Return whether ``t`` is an integer type."""
    return t is not None and t[0] == "int"
