# SPDX-License-Identifier: GPL-3.0-or-later
"""Per-object settings, saved with the .blend: Object.skinkit."""

import bpy


def _overridable(define, flags=frozenset({'LIBRARY_OVERRIDABLE'})):
    """bpy.props' define, with the settings overridable: a library override
    of a character (its object local in the shot, its mesh linked) keeps its
    binding in the shot file."""
    def make(*args, **kwargs):
        kwargs.setdefault("override", set(flags))
        return define(*args, **kwargs)
    return make


BoolProperty = _overridable(bpy.props.BoolProperty)
CollectionProperty = _overridable(bpy.props.CollectionProperty,
                                  frozenset({'LIBRARY_OVERRIDABLE', 'USE_INSERTION'}))
EnumProperty = _overridable(bpy.props.EnumProperty)
FloatProperty = _overridable(bpy.props.FloatProperty)
FloatVectorProperty = _overridable(bpy.props.FloatVectorProperty)
IntProperty = _overridable(bpy.props.IntProperty)
PointerProperty = _overridable(bpy.props.PointerProperty)
StringProperty = _overridable(bpy.props.StringProperty)

from ..deformer import handlers, live
from ..features.compare import compare
from ..features.ik import chains

METHOD_ITEMS = [
    ('LBS', "Linear Blend", "Linear blend skinning, as the Armature modifier without "
            "Preserve Volume"),
    ('DQS', "Dual Quaternion", "Dual quaternion skinning: keeps volume at twisting joints, as "
            "the Armature modifier's Preserve Volume"),
    ('BLEND', "Blend", "Per-vertex mix of Linear Blend (0) and Dual Quaternion (1), painted "
              "in a vertex group"),
    ('COR', "Center of Rotation", "Optimized centers of rotation (Le & Hodgins 2016): "
            "neither the candy wrapper of Linear Blend nor the bulge of Dual Quaternion at "
            "bending joints. Centers are computed once from the weights and cached"),
]

DQS_SCALE_ITEMS = [
    ('AUTO', "Match Blender", "As this Blender's Preserve Volume: Two-Phase before 4.0, Pivot "
             "from 4.0"),
    ('TWO_PHASE', "Two-Phase", "Bone scale and shear blended linearly before the rigid dual "
                  "quaternion blend (Kavan et al.; Blender 3.x)"),
    ('PIVOT', "Pivot", "Each bone's scale taken about the vertex (Blender 4.0+)"),
]


def _method_changed(self, context):
    live.request_update(self.id_data)


def _armature_changed(self, context):
    # Written by bind and unbind; a script setting it by hand gets the same
    # checks at the next update as a reopened file would.
    if self.bound:
        live.forget(self.id_data)
        live.request_update(self.id_data)


def _compare_toggled(self, context):
    obj = self.id_data
    if self.compare and self.bound:
        compare.enable(obj)
    else:
        compare.disable(obj)
    live.request_update(obj)


def _compare_style_changed(self, context):
    compare.style_changed(self.id_data)
    live.request_update(self.id_data)


COMPARE_STYLE_ITEMS = [
    ('NONE', "No Overlay", "Nothing drawn over the mesh: only the heat map, the figures and "
             "the side-by-side copy"),
    ('WIRE', "Wireframe", "The second method drawn as a wireframe in front of the mesh"),
    ('TRANSLUCENT', "Translucent", "The second method drawn as a translucent surface in the "
                    "chosen colour and opacity"),
]

HEAT_ITEMS = [
    ('NONE', "None", "No heat map: the mesh keeps its colours"),
    ('DIFFERENCE', "Difference", "How far apart the two methods put each vertex: blue where "
                   "they agree, red where they differ most"),
    ('STRESS', "Stress", "Change of the surface area around each vertex against rest, current "
               "method: blue where it shrinks (collapse), red where it grows (bulge, stretch)"),
]


def _is_armature(self, obj):
    return obj.type == 'ARMATURE'


def _ik_changed(self, context):
    if context is not None and getattr(context, "scene", None) is not None:
        handlers.run_now(context.scene)


def _ik_toggled(self, context):
    chains.forget_fk(self.id_data)  # the pose now is the FK pose to start from
    _ik_changed(self, context)


class SkinKitIKChain(bpy.types.PropertyGroup):
    """A two-bone IK chain of an armature; `name` labels it."""
    enabled: BoolProperty(name="Enabled", default=True, update=_ik_toggled,
                          description="Solve this chain live; off, its bones keep their own "
                                      "(FK) pose")
    upper: StringProperty(name="Upper", description="The chain's first bone (thigh, upper arm)",
                          update=_ik_toggled)
    lower: StringProperty(name="Lower", description="Its child (shin, forearm)", update=_ik_toggled)
    end: StringProperty(name="End", description="Optional: the bone whose head is the effector "
                        "(foot, hand); without one, the lower bone's tail", update=_ik_changed)
    target: PointerProperty(name="Target", type=bpy.types.Object, update=_ik_changed,
                            description="What the effector reaches for (an object, or a bone of "
                                        "an armature with Target Bone)")
    target_bone: StringProperty(name="Target Bone", update=_ik_changed,
                                description="The bone of the target armature that the effector "
                                            "reaches for (empty: the armature object itself)")
    pole: PointerProperty(name="Pole", type=bpy.types.Object, update=_ik_changed,
                          description="The knee or elbow points towards it")
    pole_bone: StringProperty(name="Pole Bone", update=_ik_changed,
                              description="The bone of the pole armature that the knee or elbow "
                                          "points towards (empty: the armature object itself)")
    pole_angle: FloatProperty(name="Pole Angle", default=0.0, subtype='ANGLE', update=_ik_changed,
                              description="Turns the bend plane about the root-target line")
    soften: FloatProperty(name="Soften", default=0.0, min=0.0, max=1.0, subtype='FACTOR',
                          update=_ik_changed,
                          description="Soft IK: ease in the last part of the reach so the limb "
                                      "never snaps straight (share of the chain length)")
    max_stretch: FloatProperty(name="Max Stretch", default=1.0, min=1.0, max=10.0,
                               update=_ik_changed,
                               description="Bones may stretch up to this ratio to reach")
    weight: FloatProperty(name="FK/IK", default=1.0, min=0.0, max=1.0, subtype='FACTOR',
                          update=_ik_changed, description="0: the FK pose, 1: the IK solution")


KERNEL_ITEMS = [
    ('GAUSSIAN', "Gaussian", "Smooth and local: the corrective fades out within Radius of its "
                 "pose"),
    ('THIN_PLATE', "Thin Plate", "Smooth and broad: every sculpted pose blends into every "
                   "other; Radius is not used"),
    ('MULTIQUADRIC', "Multiquadric", "Smooth and broad, softened near each pose by Radius"),
    ('LINEAR', "Linear", "The simplest blend, by straight distance between poses, with a "
               "crease at each sculpted pose"),
]
READER_ITEMS = [
    ('BOTH', "Rotation", "The driver bones' whole rotation: where they point and their twist"),
    ('SWING', "Swing", "Only where the driver bones point; twisting them does not change the "
              "corrective"),
    ('TWIST', "Twist", "Only the twist of each driver bone about its length"),
]


class SkinKitCorrectiveDriver(bpy.types.PropertyGroup):
    """A driver bone (`name`) and its local rotation at the corrective's pose."""
    rotation: FloatVectorProperty(name="Rotation", size=4, default=(1.0, 0.0, 0.0, 0.0),
                                  subtype='QUATERNION', update=_method_changed,
                                  description="The bone's rotation at the corrective's pose "
                                              "(relative to its parent)")


class SkinKitCorrective(bpy.types.PropertyGroup):
    """A pose-space corrective; its delta is the shape key 'SkinKit: <name>'."""
    mute: BoolProperty(name="Mute", default=False, update=_method_changed,
                       description="Turn this corrective off (its sculpted shape is kept)")
    drivers: CollectionProperty(type=SkinKitCorrectiveDriver, name="Drivers",
                                description="The bones whose rotation turns the corrective on")
    kernel: EnumProperty(name="Falloff", items=KERNEL_ITEMS, default='GAUSSIAN',
                         update=_method_changed,
                         description="How the corrective fades between its pose and the others")
    radius: FloatProperty(name="Radius", default=0.0, min=0.0, subtype='ANGLE',
                          update=_method_changed,
                          description="How far the driver bones turn from the pose before the "
                                      "corrective fades (0: chosen from the distances between "
                                      "the sculpted poses)")
    reader: EnumProperty(name="Reads", items=READER_ITEMS, default='BOTH',
                         update=_method_changed,
                         description="What of the driver bones' rotation turns the corrective "
                                     "on")


class SkinKitBone(bpy.types.PropertyGroup):
    """One bound bone; `name` (from PropertyGroup) is the bone and vertex group name."""


class SkinKitSettings(bpy.types.PropertyGroup):
    method: EnumProperty(name="Method", items=METHOD_ITEMS, default='LBS',
                         description="Skinning method, switchable live",
                         update=_method_changed)
    blend_group: StringProperty(
        name="Blend Group", default="",
        description="Vertex group whose weights mix Linear Blend (0) into Dual Quaternion (1) "
                    "per vertex for the Blend method; none: 0.5 everywhere",
        update=_method_changed)
    dqs_scale: EnumProperty(
        name="Bone Scale", items=DQS_SCALE_ITEMS, default='AUTO',
        description="How Dual Quaternion (and Blend) treat scaled bones",
        update=_method_changed)
    smooth_pruning: BoolProperty(
        name="Smooth Pruning", default=False,
        description="With an Influence Limit: subtract the largest dropped weight before "
                    "renormalizing, so that limiting influences does not crease the surface. "
                    "Takes effect at the next bind")
    compare: BoolProperty(
        name="Compare", default=False, update=_compare_toggled,
        description="Show a second skinning method at the same time, its difference as a heat "
                    "map, and live figures")
    compare_method: EnumProperty(name="With", items=METHOD_ITEMS, default='DQS',
                                 description="The method to compare the current one with",
                                 update=_method_changed)
    compare_style: EnumProperty(name="Overlay", items=COMPARE_STYLE_ITEMS, default='NONE',
                                update=_compare_style_changed,
                                description="How the second method is drawn over the mesh")
    compare_color: FloatVectorProperty(
        name="Color", subtype='COLOR', size=4, min=0.0, max=1.0, default=(0.85, 0.25, 1.0, 0.5),
        description="Colour (and, for Translucent, opacity) of the second method",
        update=_compare_style_changed)
    compare_side_by_side: BoolProperty(
        name="Side by Side", default=False, update=_compare_style_changed,
        description="Move the second method aside by the offset instead of overlaying it")
    compare_offset: FloatVectorProperty(
        name="Offset", subtype='TRANSLATION', size=3, default=(1.0, 0.0, 0.0),
        description="Where the side-by-side copy goes, in the mesh's local space",
        update=_compare_style_changed)
    compare_heat: EnumProperty(name="Heat Map", items=HEAT_ITEMS, default='DIFFERENCE',
                               update=_method_changed,
                               description="Colour the mesh by the difference between the two "
                                           "methods, or by where the current one squashes and "
                                           "stretches (Show Heat in Viewport to see it)")
    compare_auto_range: BoolProperty(
        name="Auto Range", default=True, update=_method_changed,
        description="Scale the heat map to this frame's largest value")
    compare_range: FloatProperty(
        name="Range", default=0.01, min=1e-6, soft_max=1.0, precision=4,
        description="The value shown as the hottest colour (Difference: a distance; Stress: "
                    "a relative area change)", update=_method_changed)
    compare_object: PointerProperty(type=bpy.types.Object, options={'HIDDEN'},
                                    description="The companion object holding the second method")
    correctives: CollectionProperty(type=SkinKitCorrective, name="Correctives",
                                    description="Shapes sculpted for poses, applied before "
                                                "skinning")
    corrective_active: IntProperty(options={'HIDDEN'},
                                   description="The corrective selected in the list")
    corrective_revision: IntProperty(options={'HIDDEN'},
                                     description="Bumped when a corrective's shape key is written")
    corrective_sculpt: PointerProperty(type=bpy.types.Object, options={'HIDDEN'},
                                       description="The posed copy being sculpted")
    corrective_editing: StringProperty(options={'HIDDEN'},
                                       description="The corrective the sculpt replaces")
    ik_chains: CollectionProperty(type=SkinKitIKChain, name="IK Chains",
                                  description="Two-bone IK chains solved live on this armature")
    ik_active: IntProperty(options={'HIDDEN'}, description="The IK chain selected in the list")
    cor_key: StringProperty(options={'HIDDEN'},
                            description="Hash of the inputs of the cached COR centers")
    cor_fallbacks: IntProperty(options={'HIDDEN'},
                               description="Vertices skinned as Linear Blend by Center of Rotation")
    max_influences: IntProperty(
        name="Influence Limit", default=0, min=0, max=64,
        description="Bones that may move each vertex, the heaviest kept (0: every bone with a "
                    "weight, as the Armature modifier; each B-Bone segment joint counts as "
                    "one). Takes effect at the next bind")

    # Binding state, written by skinkit.bind and cleared by skinkit.unbind.
    bound: BoolProperty(name="Bound", default=False, options={'HIDDEN'},
                        description="Whether SkinKit deforms this mesh")
    armature: PointerProperty(name="Armature", type=bpy.types.Object, poll=_is_armature,
                              options={'HIDDEN'}, update=_armature_changed,
                              description="The armature the mesh is bound to")
    bones: CollectionProperty(type=SkinKitBone, options={'HIDDEN'},
                              description="The bones the mesh is bound to")
    armature_modifier: StringProperty(options={'HIDDEN'},
                                      description="The Armature modifier SkinKit took over (it "
                                                  "stays on, deforming nothing)")
    deformer_modifier: StringProperty(options={'HIDDEN'},
                                      description="SkinKit's own modifier")
    carrier: PointerProperty(type=bpy.types.Object, options={'HIDDEN'},
                             description="The point cloud SkinKit writes the deformed positions "
                                         "into (SkinKit's own object, in no scene)")
    saved_vertex_groups: BoolProperty(options={'HIDDEN'},
                                      description="The Armature modifier's Vertex Groups "
                                                  "toggle before Bind")
    saved_envelopes: BoolProperty(options={'HIDDEN'},
                                  description="The Armature modifier's Bone Envelopes toggle "
                                              "before Bind")
    prestack: StringProperty(options={'HIDDEN'},
                             description="Hash of the modifiers before the Armature modifier "
                                         "and their settings at bind time")
    # Bindings made by SkinKit before carriers: the Armature modifier was off.
    saved_show_viewport: BoolProperty(options={'HIDDEN'},
                                      description="The Armature modifier's viewport toggle "
                                                  "before Bind (earlier SkinKit bindings)")
    saved_show_render: BoolProperty(options={'HIDDEN'},
                                    description="The Armature modifier's render toggle before "
                                                "Bind (earlier SkinKit bindings)")
    vertex_count: IntProperty(options={'HIDDEN'}, description="Vertices at bind time")
    topology: StringProperty(options={'HIDDEN'},
                             description="Hash of the mesh topology at bind time")


CLASSES = (SkinKitCorrectiveDriver, SkinKitCorrective, SkinKitIKChain, SkinKitBone,
           SkinKitSettings)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register():
    _register_classes()
    bpy.types.Object.skinkit = PointerProperty(type=SkinKitSettings)


def unregister():
    del bpy.types.Object.skinkit
    _unregister_classes()
