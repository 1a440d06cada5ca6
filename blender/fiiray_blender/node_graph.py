"""Walking shader node trees: what feeds a socket, seen through reroutes and muted links."""

from __future__ import annotations

import bpy


def linked_output(socket: bpy.types.NodeSocket) -> bpy.types.NodeSocket | None:
    """The output socket that really feeds `socket`, or None when nothing does."""
    while socket.is_linked:
        link = socket.links[0]
        if link.is_muted or not link.is_valid:
            return None
        node = link.from_node
        if node.bl_idname == "NodeReroute":
            socket = node.inputs[0]
            continue
        if node.mute:
            # A muted node passes its first input of the same kind through, if it has one.
            passed = next((i for i in node.inputs if i.type == link.from_socket.type), None)
            if passed is None:
                return None
            socket = passed
            continue
        return link.from_socket
    return None


def output_node(tree: bpy.types.NodeTree, idname: str) -> bpy.types.Node | None:
    """The active output node for Cycles (Blender's own rule: active one, target All or Cycles)."""
    outputs = [
        n
        for n in tree.nodes
        if n.bl_idname == idname and getattr(n, "target", "ALL") in ("ALL", "CYCLES")
    ]
    return next((n for n in outputs if n.is_active_output), outputs[0] if outputs else None)


def constant(socket: bpy.types.NodeSocket) -> float | tuple[float, float, float]:
    """An unlinked socket's value: a colour as linear RGB, a number as a float."""
    value = socket.default_value
    if socket.type == "RGBA":
        return (float(value[0]), float(value[1]), float(value[2]))
    if socket.type == "VECTOR":
        return (float(value[0]), float(value[1]), float(value[2]))
    return float(value)
