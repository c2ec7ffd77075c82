"""Pictures of a mission's tree: a unicode outline for the terminal and a Graphviz dot graph."""

from __future__ import annotations

from ..bt.registry import node_types
from ..bt.subtree import SUBTREE
from .tree_spec import NodeDecl, TreeDecl

SYMBOLS = {"Sequence": "→", "Selector": "?", "Parallel": "⇉", "Recovery": "↻", "RoundRobin": "⟳",
           "Preempt": "⚡"}
CATEGORY_SYMBOL = {"decorator": "◇", "action": "▶", "condition": "◆", "composite": "●"}
DOT_SHAPES = {"composite": "box", "decorator": "ellipse", "action": "box", "condition": "diamond"}


def _label(decl: NodeDecl) -> str:
    params = ", ".join(f"{k}={v}" for k, v in decl.params.items() if v is not None)
    name = decl.type if decl.name == decl.type else f"{decl.name} ({decl.type})"
    return f"{name} [{params}]" if params else name


def _expand(decl: NodeDecl, tree: TreeDecl) -> tuple[NodeDecl, str | None]:
    if decl.type == SUBTREE:
        return tree.subtrees[decl.params["tree"]], decl.params["tree"]
    return decl, None


def unicode_tree(tree: TreeDecl) -> str:
    """An indented outline of the tree, subtrees expanded and marked."""
    registry = node_types()
    lines: list[str] = []

    def walk(decl: NodeDecl, prefix: str, last: bool, top: bool) -> None:
        decl, sub = _expand(decl, tree)
        symbol = SYMBOLS.get(decl.type, CATEGORY_SYMBOL.get(registry[decl.type].category, "•"))
        branch = "" if top else ("└── " if last else "├── ")
        note = f"   ⟨subtree {sub}⟩" if sub else ""
        lines.append(f"{prefix}{branch}{symbol} {_label(decl)}{note}")
        child_prefix = prefix + ("" if top else ("    " if last else "│   "))
        for i, child in enumerate(decl.children):
            walk(child, child_prefix, i == len(decl.children) - 1, False)

    if tree.root is not None:
        walk(tree.root, "", True, True)
    return "\n".join(lines)


def dot_tree(tree: TreeDecl, title: str = "mission") -> str:
    """The tree as a Graphviz digraph (``dot -Tpng tree.dot -o tree.png``)."""
    registry = node_types()
    out = [f'digraph "{title}" {{', "  graph [rankdir=TB, fontname=Helvetica];",
           "  node [fontname=Helvetica, fontsize=10];"]
    counter = [0]

    def walk(decl: NodeDecl) -> str:
        decl, sub = _expand(decl, tree)
        counter[0] += 1
        nid = f"n{counter[0]}"
        cat = registry[decl.type].category
        label = _label(decl).replace('"', '\\"') + (f"\\n(subtree {sub})" if sub else "")
        style = ', style=filled, fillcolor="#dde8f8"' if cat == "composite" else ""
        out.append(f'  {nid} [label="{label}", shape={DOT_SHAPES.get(cat, "box")}{style}];')
        for child in decl.children:
            out.append(f"  {nid} -> {walk(child)};")
        return nid

    if tree.root is not None:
        walk(tree.root)
    out.append("}")
    return "\n".join(out) + "\n"
