# SPDX-License-Identifier: GPL-3.0-or-later
"""Whether every text SkinKit draws in its panels fits the width the layout
gives it, in the real window.

Each SkinKit panel's draw (and header, and UI list row) is wrapped: the
panel draws through a recording proxy of its layout (which knows the icons),
and after it Blender's own `UILayout.introspect()` gives the tree of rows,
columns, splits and boxes with every button's type and text. The check then
gives each node its width as Blender's layout engine does (a column: its
full width; a property split: 40% for the name, 60% for the value; a box:
less its padding; a row: in proportion to the items' estimated widths) and compares each text's width in the
UI font (`blf.dimensions`, the size and DPI Blender draws with) plus the
button's icon and text margins against it. A text that does not fit is one
Blender shortens with "..." on screen.

Button type numbers are those of 3.4 (the one Blender here with a window).
"""

import os

import blf
import bpy

# eButType values (3.4): what kind of button introspect() reports.
BUT, ROW, TEXT, MENU, NUM, NUM_SLIDER = 512, 1024, 1536, 2048, 3072, 3584
TOGGLE, ICON_TOGGLE, BUT_TOGGLE, CHECKBOX = 4096, 5120, 6144, 6656
LABEL, ROUNDBOX = 10240, 14336
CHECKED = {BUT, ROW, TEXT, MENU, NUM, NUM_SLIDER, TOGGLE, ICON_TOGGLE, BUT_TOGGLE, CHECKBOX,
           LABEL}

records = []  # (panel id, part, tree, width, scale, icon texts)
last_seen = set()  # the panels of the last problems() call


def ui_scale():
    return float(bpy.context.preferences.system.ui_scale)


def text_width(text, scale):
    """Width of text in pixels as Blender 3.4 draws widget text."""
    points = float(bpy.context.preferences.ui_styles[0].widget.points)
    if bpy.app.version < (4, 0, 0):
        blf.size(0, points, int(round(72 * scale)))
    else:
        blf.size(0, points * scale)
    return blf.dimensions(0, text)[0]


class _Recorder:
    """Forwards every call to a real UILayout; remembers the texts drawn
    with an icon (introspect() does not report icons)."""

    ITEMS = {"label", "operator", "prop", "prop_search", "prop_enum", "menu", "popover"}
    LAYOUTS = {"row", "column", "box", "split", "column_flow", "grid_flow"}

    def __init__(self, layout, icons):
        object.__setattr__(self, "_layout", layout)
        object.__setattr__(self, "_icons", icons)

    def __getattr__(self, name):
        attr = getattr(self._layout, name)
        if name in self.LAYOUTS:
            return lambda *a, **k: _Recorder(attr(*a, **k), self._icons)
        if name in self.ITEMS:
            def item(*a, **k):
                icon = k.get("icon", 'NONE')
                if icon not in ('NONE', 'BLANK1') or k.get("icon_value"):
                    self._icons.add(_item_text(name, a, k))
                a = [x._real if isinstance(x, _Self) else x for x in a]
                return attr(*a, **k)
            return item
        return attr

    def __setattr__(self, name, value):
        setattr(self._layout, name, value)


def _item_text(kind, args, kwargs):
    """The text an item call draws, as introspect() will report it (None:
    the property's own name, matched by any text)."""
    if "text" in kwargs:
        return kwargs["text"]
    if kind == "label":
        return args[0] if args else ""
    if kind == "operator":
        idname = args[0] if args else kwargs.get("operator")
        module, name = idname.split(".")
        return getattr(getattr(bpy.ops, module), name).get_rna_type().name
    return None


class _Self:
    """The panel (or operator) as its draw sees it, with the recording layout."""

    def __init__(self, real, layout):
        object.__setattr__(self, "_real", real)
        object.__setattr__(self, "layout", layout)

    def __getattr__(self, name):
        return getattr(self._real, name)

    def __setattr__(self, name, value):
        setattr(self._real, name, value)


def install(prefix="SKINKIT_"):
    """Wraps the draw functions of every registered panel and UI list whose
    bl_idname (or class name) starts with prefix."""
    for cls in bpy.types.Panel.__subclasses__():
        if getattr(cls, "bl_idname", cls.__name__).startswith(prefix):
            _wrap_panel(cls)
    for cls in bpy.types.UIList.__subclasses__():
        if cls.__name__.startswith(prefix):
            _wrap_list(cls)


def _wrap_panel(cls):
    for part in ("draw", "draw_header"):
        original = cls.__dict__.get(part)
        if original is not None and not getattr(original, "_fit_wrapped", False):
            setattr(cls, part, _wrapped_draw(cls, part, original))


def _wrapped_draw(cls, part, original):
    def wrapped(self, context):
        icons = set()
        original(_Self(self, _Recorder(self.layout, icons)), context)
        scale = ui_scale()
        width = context.region.width - 34 * scale
        if part == "draw_header":
            # The header: its arrow and grip, the drawn items and the label.
            tree = {"type": 'LAYOUT_ROW', "items": self.layout.introspect()[0]["items"] + [
                {"type": LABEL, "draw_string": cls.bl_label}]}
            width -= 40 * scale
        else:
            tree = self.layout.introspect()[0]
        records.append((cls.bl_idname, part, tree, width, scale, icons))
    wrapped._fit_wrapped = True
    return wrapped


def install_dialog(cls, width):
    """Wraps an operator's draw, shown in a dialog `width` wide (at scale 1)."""
    original = cls.__dict__["draw"]
    if getattr(original, "_fit_wrapped", False):
        return

    def draw(self, context):
        icons = set()
        original(_Self(self, _Recorder(self.layout, icons)), context)
        scale = ui_scale()
        tree = self.layout.introspect()[0]
        records.append((cls.__name__, "draw", tree, (width - 20) * scale, scale, icons))
    draw._fit_wrapped = True
    cls.draw = draw


def _wrap_list(cls):
    original = cls.__dict__["draw_item"]
    if getattr(original, "_fit_wrapped", False):
        return

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname,
                  index=0, flt_flag=0):
        icons = set()
        original(self, context, _Recorder(layout, icons), data, item, icon, active_data,
                 active_propname)
        scale = ui_scale()
        # The list beside its column of + - buttons, less the row's margins.
        width = context.region.width - 34 * scale - 52 * scale
        records.append((cls.__name__, "draw_item", layout.introspect()[0], width, scale, icons))
    draw_item._fit_wrapped = True
    cls.draw_item = draw_item


def need(item, scale, icons):
    """Pixels a button needs to show its whole text (0: nothing to check):
    the text, the icon (0.8 unit), the check box or drop-down arrow, the
    text margins. Fitted to where 3.4 draws "..." (see the self-test)."""
    text = item.get("draw_string", "")
    kind = item.get("type")
    if not text or kind not in CHECKED:
        return 0.0
    unit = 20 * scale
    icon = 0.8 * unit if (text in icons or (None in icons and kind != LABEL)) else 0.0
    if kind in (NUM, NUM_SLIDER):
        # Name on the left, value on the right, inside the arrows' room.
        return text_width(text.replace(": ", ""), scale) + icon + 1.5 * unit
    width = text_width(text, scale) + icon
    if kind == LABEL:
        return width + 0.3 * unit
    if kind == CHECKBOX:
        return width + 1.3 * unit
    if kind == MENU:
        return width + 1.05 * unit  # the drop-down arrow
    return width + 0.25 * unit


def estimate(node, scale):
    """The width Blender's row layout asks for an item; a row gives each item
    its share in proportion. In a panel (the layout grows down, not across)
    3.4 asks 10 units for every item with text or a value and one unit for an
    icon alone, whatever the text; an item's name beside its value (the
    label ending in ':' that a property without the split draws) asks a third
    of that. A row asks the sum of its items, a column the largest."""
    unit = 20 * scale
    kind = node.get("type")
    if isinstance(kind, str):
        sizes = [estimate(i, scale) for i in node.get("items", [])
                 if i.get("type") != ROUNDBOX]
        if not sizes:
            return 0.0
        return sum(sizes) if kind == 'LAYOUT_ROW' else max(sizes)
    text = node.get("draw_string", "")
    if node.get("_name_label"):
        return 10 * unit / 3
    if not text and kind in (BUT, TOGGLE, ICON_TOGGLE, BUT_TOGGLE, CHECKBOX, LABEL):
        return unit
    return 10 * unit


def check_node(node, width, scale, icons, where, problems):
    kind = node.get("type")
    if not isinstance(kind, str):
        needed = need(node, scale, icons)
        if os.environ.get("SKINKIT_FIT_DEBUG") and needed:
            print("fit: %s '%s' type %s needs %.0f has %.0f" % (where, node["draw_string"],
                                                               kind, needed, width))
        if needed > width + 0.5:
            problems.append("%s: '%s' needs %.0f px, has %.0f" % (where, node["draw_string"],
                                                                 needed, width))
        return
    items = [i for i in node.get("items", []) if i.get("type") != ROUNDBOX]
    if kind == 'LAYOUT_BOX':
        width -= 10 * scale
    if kind == 'LAYOUT_SPLIT' and len(items) == 2:
        widths = [0.4 * width, 0.6 * width]  # Blender's property split
    elif kind == 'LAYOUT_SPLIT' and items:
        widths = [width / len(items)] * len(items)
    elif kind == 'LAYOUT_ROW' and items:
        for a, b in zip(items, items[1:]):
            if a.get("type") == LABEL and a.get("draw_string", "").endswith(":") and \
                    not isinstance(b.get("type"), str):
                a["_name_label"] = True
        sizes = [estimate(i, scale) for i in items]
        total = sum(sizes) or 1.0
        widths = [width * s / total for s in sizes]
    else:
        widths = [width] * len(items)
    for item, w in zip(items, widths):
        check_node(item, w, scale, icons, where, problems)


def problems():
    """Every text of the recorded draws that does not fit, then forgets them."""
    found = []
    seen = set()
    for panel, part, tree, width, scale, icons in records:
        if os.environ.get("SKINKIT_FIT_DEBUG") == "2":
            print("fit tree: %s.%s %.0f px: %r" % (panel, part, width, tree))
        check_node(tree, width, scale, icons, "%s.%s" % (panel, part), found)
        seen.add(panel)
    records.clear()
    last_seen.clear()
    last_seen.update(seen)
    return sorted(set(found)), seen
