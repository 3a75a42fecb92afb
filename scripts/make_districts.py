"""Write ``assets/districts.json``: the district-kind table of the shared repository (42 kinds in
7 families), a style table in the schema of ``assets/styles.json``.

Each kind is described below as data: its facade and ground-floor textures (the ``facade`` and
``facade_ground`` generators of :mod:`selfhelp_env.world.textures`), its pavement, its building
forms and its furniture. The JSON is what the world reads; this script is how it was written.

    python scripts/make_districts.py [--out assets/districts.json]
"""

from __future__ import annotations

import argparse
import copy
import json
from pathlib import Path

FACADE_COUNT, GROUND_COUNT = 5, 5

# texture kinds shared by every kind (module materials, roads, vegetation, cars)
SHARED = {
    "asphalt": ("asphalt", 1, {}), "marking": ("marking", 1, {}), "car_side": ("car_side", 6, {}),
    "foliage": ("foliage", 3, {}), "hedge": ("hedge", 2, {}), "bark": ("bark", 2, {}), "grass": ("grass", 2, {}),
    "flowers": ("flowers", 2, {}), "gravel": ("paving", 1, {"kind": "gravel"}), "concrete": ("concrete", 2, {}),
    "paving": ("paving", 2, {"kind": "slabs"}), "setts": ("paving", 2, {"kind": "setts"}),
    "stone": ("medieval_facade", 2, {}), "glass_curtain": ("modern_facade", 2, {"style": "curtain"}),
    "fascia": ("fascia", 12, {}), "awning": ("awning", 3, {}), "shopfront": ("shopfront", 4, {}), "road_sign": ("road_sign", 6, {}),
    "container": ("container_side", 8, {}), "wood": ("wood", 1, {}), "water": ("metal", 1, {"colour": "blue"}),
    "lantern": ("metal", 1, {"colour": "white"}), "metal_black": ("metal", 1, {"colour": "black"}),
    "metal_grey": ("metal", 1, {"colour": "grey"}), "metal_yellow": ("metal", 1, {"colour": "yellow"}),
    "metal_green": ("metal", 1, {"colour": "green"}), "metal_red": ("metal", 1, {"colour": "red"}),
    "roof_slate": ("roof_tiles", 2, {"colour": "slate"}), "roof_clay": ("roof_tiles", 2, {"colour": "clay"}),
    "roof_brown": ("roof_tiles", 1, {"colour": "brown"}), "roof_green": ("roof_tiles", 1, {"colour": "green"}),
    "roof_flat": ("roof", 1, {}), "mesh": ("surface", 1, {"kind": "mesh"}),
    "road_tarmac": ("road", 1, {"kind": "tarmac"}), "road_patched": ("road", 1, {"kind": "patched"}),
    "road_red": ("road", 1, {"kind": "red"}), "road_cobbles": ("road", 1, {"kind": "cobbles"}),
    "road_slabs": ("road", 1, {"kind": "slabs"}),
}


def use(module, **kw):
    return {"module": module, **kw}


def street(facade, ground, storeys, bays, gap, setback, *, p=1.0, theme="street", storey=3.2, bay=3.5, depth=8.0,
           roof=(), facade_modules=(), front=(), kerb=()):
    return {"type": "street", "p": p, "theme": theme, "storeys": list(storeys), "storey": storey, "bays": list(bays),
            "bay": bay, "gap": list(gap), "setback": list(setback), "depth": depth, "facade": [facade], "ground": [ground],
            "roof": list(roof), "facade_modules": list(facade_modules), "front": list(front), "kerb": list(kerb)}


def open_block(ground, *, p, theme, interior=(), centre=(), front=(), kerb=()):
    out = {"type": "open", "p": p, "theme": theme, "ground": ground, "interior": list(interior), "front": list(front),
           "kerb": list(kerb)}
    if centre:
        out["centre"] = list(centre)
    return out


def CAR(p, every=5.5):  # parked cars, drawn per pass
    return use("car", every=every, p=p, parked=True)


def VAN(p, every=9.0):
    return use("van", every=every, p=p, parked=True)


# kind -> (family, label, facade params, ground params, pavement surface, extra textures, style body)
KINDS: dict[str, dict] = {}


def kind(name, family, label, facade, ground, pavement, blocks, *, road="road_tarmac", slots=None, tint=0.15,
         wall=None, extra=None):
    KINDS[name] = dict(family=family, label=label, facade=facade, ground=ground, pavement=pavement, blocks=blocks,
                       road=road, slots=slots or {}, tint=tint, wall=wall, extra=extra or {})


F, G, P = "_f", "_g", "_pv"

# ------------------------------------------------------------------ business
kind("biz_curtain", "business", "glass curtain-wall towers",
     dict(wall="glass", colour=["glass_blue", "glass_green", [50, 70, 95]], window="grid", cols=4, rows=3, win=[0.96, 0.94],
          win_top=0.03, sill=False, pilasters=6, pilaster_colour=["silver", "charcoal"], string="floor",
          string_colour=["silver", "charcoal"], transom=0.7, frame="silver"),
     dict(wall="panels", colour="charcoal", finish="metal", layout=[["glass", "glass"], ["glass", "door_glazed", "glass"]],
          mullion_px=48, cornice=14, cornice_colour="charcoal"),
     ("slabs", "portland", [96, 96]),
     [street("biz_curtain_f", "biz_curtain_g", (8, 13), (3, 5), (0, 0), (0.0, 1.0), p=0.85, theme="towers", storey=3.8,
             depth=12.0, roof=[use("roof_plant", scale_x=True)], facade_modules=[use("canopy", p=0.4)],
             kerb=[use("lamp_double", every=14.0), use("bollard", every=3.0, p=0.8), use("road_sign", every=18.0, p=0.4),
                   CAR(0.15)]),
      open_block("biz_curtain_pv", p=0.15, theme="plaza", interior=[use("planter", every=9.0, p=0.6)],
                 centre=[use("fountain")], kerb=[use("lamp_double", every=14.0), use("bollard", every=3.0)])],
     slots={"roof": "concrete", "trim": "metal_grey"}, tint=0.1)

kind("biz_ribbon", "business", "ribbon-window office slabs on pilotis",
     dict(wall="panels", colour=["white", "portland", "silver"], panel=[512, 57], joint=2, window="ribbon", rows=3,
          win=[1.0, 0.42], win_top=0.3, mullion_px=40, frame=["charcoal", "steel"], sill_colour="silver"),
     dict(wall="panels", colour="dark_grey", panel=[512, 256], layout=["column", "column", "column", "column"],
          column_colour=["white", "portland"], column_w=0.3),
     ("block", "grey", [40, 20]),
     [street("biz_ribbon_f", "biz_ribbon_g", (4, 7), (4, 7), (0, 4.0), (1.0, 3.0), p=0.9, theme="slabs", storey=3.5,
             depth=12.0, roof=[use("roof_parapet", scale_x=True)],
             kerb=[use("lamp_column", every=20.0), use("bus_shelter", every=40.0, p=0.5, at=10.0),
                   use("bollard_concrete", every=6.0, p=0.5), CAR(0.3)]),
      open_block("grass", p=0.1, theme="lawn", interior=[use("street_tree", every=12.0, p=0.5)],
                 kerb=[use("lamp_column", every=20.0)])],
     slots={"roof": "concrete", "trim": "metal_grey"}, tint=0.1)

kind("biz_brutal", "business", "board-marked concrete blocks",
     dict(wall="panels", colour=["concrete", [140, 138, 130]], finish="board", panel=[256, 128], joint=4, window="square",
          per_bay=2, win=[0.62, 0.34], win_top=0.3, frame="charcoal", frame_px=8, sill=False, cols=2, rows=2),
     dict(wall="panels", colour="concrete", finish="board", panel=[256, 128], joint=4,
          layout=[["blank", "door_glazed", "vent"], ["vent", "blank", "door_glazed"]], frame="charcoal", plinth=20,
          plinth_colour="charcoal"),
     ("block", "concrete", [64, 32]),
     [street("biz_brutal_f", "biz_brutal_g", (5, 9), (3, 6), (0, 0), (0.0, 2.0), p=0.85, theme="concrete", storey=3.4,
             depth=12.0, roof=[use("roof_parapet", scale_x=True)],
             kerb=[use("lamp_column", every=18.0), use("bollard_concrete", every=4.0, p=0.9), use("bin", every=14.0, p=0.5),
                   CAR(0.25)]),
      open_block("concrete", p=0.15, theme="concourse", interior=[use("bollard_concrete", every=6.0, p=0.6)],
                 kerb=[use("lamp_column", every=18.0)])],
     slots={"roof": "concrete", "trim": "concrete"}, tint=0.08)

kind("biz_bank", "business", "Edwardian stone banks and chambers",
     dict(wall="ashlar", colour=["portland", "ivory"], course=36, block=[80, 150], window="arched", win=[0.44, 0.62],
          win_top=0.2, panes=[2, 3], frame="white", lintel="keystone", lintel_colour="portland", lintel_px=16,
          pilasters=26, pilaster_colour="portland", string="floor", string_colour="portland", quoins=True),
     dict(wall="ashlar", colour=["portland", "ivory"], course=32, block=[70, 120], rustic=True,
          layout=[["arch", "arch"], ["arch", "door", "arch"]], pier=0.22, plinth=24, plinth_colour="dark_grey",
          door_surround="portland", door_colour=["black", "navy", "green"]),
     ("slabs", [190, 185, 170], [64, 48]),
     [street("biz_bank_f", "biz_bank_g", (4, 6), (2, 4), (0, 0), (0.0, 0.3), theme="chambers", storey=4.2, depth=10.0,
             roof=[use("balustrade", repeat=1.2)], facade_modules=[use("hanging_sign", p=0.2, at=1.0)],
             kerb=[use("lamp_victorian", every=14.0), use("bollard_stone", every=4.0, p=0.7),
                   use("phone_box", every=30.0, p=0.4, at=6.0), CAR(0.35)])],
     slots={"roof": "stone", "trim": "stone"}, tint=0.08)

kind("biz_tech", "business", "metal-clad tech campus with punched windows",
     dict(wall="panels", colour=["silver", "dark_grey", [180, 170, 150]], finish="metal", panel=[64, 128], joint=2,
          window="square", per_bay=3, win=[0.6, 0.5], win_top=0.25, frame="charcoal", frame_px=5, sill=False,
          stagger=True, skip=0.25),
     dict(wall="panels", colour=["silver", "dark_grey"], finish="metal", panel=[64, 256], joint=2,
          layout=[["glass", "door_glazed", "glass"], ["glass", "glass", "door_glazed"]], mullion_px=96, fascia="firm",
          fascia_px=36, fascia_colour=[[240, 240, 235], [20, 20, 20]]),
     ("resin", [175, 168, 150], None),
     [street("biz_tech_f", "biz_tech_g", (3, 5), (4, 6), (3.0, 8.0), (4.0, 7.0), p=0.8, theme="campus", storey=3.6,
             depth=12.0, roof=[use("roof_parapet", scale_x=True)],
             front=[use("planter_box", every=6.0, p=0.6, y=2.0), use("bike_rack", every=10.0, p=0.5, y=3.5)],
             kerb=[use("lamp_modern", every=12.0), use("bike_rack", every=15.0, p=0.5), CAR(0.15)]),
      open_block("grass", p=0.2, theme="campus lawn", interior=[use("poplar", every=10.0, p=0.5)],
                 front=[use("planter_box", every=8.0, p=0.6)], kerb=[use("lamp_modern", every=12.0)])],
     slots={"roof": "concrete", "trim": "metal_grey"}, tint=0.1)

kind("biz_deco", "business", "Art Deco rendered blocks with steel windows",
     dict(wall="render", colour=["white", "ivory", [225, 215, 200]], finish="smooth", groove=40, window="industrial",
          per_bay=2, win=[0.6, 0.48], win_top=0.22, panes=[3, 4], frame=["black", "green"], string="sill",
          string_colour="white", sill=False, fins=10, fin_colour="white"),
     dict(wall="render", colour=["white", "ivory"], finish="smooth", groove=32,
          layout=[["window", "door_glazed", "window"]], window="industrial", panes=[4, 3], g_win=[0.8, 0.55], frame="black",
          sill=False, fascia="firm", fascia_px=30, fascia_colour=[[20, 20, 20], [30, 60, 120]]),
     ("slabs", "grey", [48, 48]),
     [street("biz_deco_f", "biz_deco_g", (4, 6), (2, 4), (0, 0), (0.0, 0.5), theme="deco", storey=3.4, depth=10.0,
             roof=[use("roof_parapet", scale_x=True)], facade_modules=[use("canopy", p=0.3)],
             kerb=[use("lamp_modern", every=16.0), use("road_sign", every=20.0, p=0.5), use("bin", every=12.0, p=0.4),
                   CAR(0.35)])],
     slots={"roof": "concrete", "trim": "lantern"}, tint=0.1)

# ------------------------------------------------------------------ terraces
kind("ter_victorian", "terraces", "Victorian red-brick bay terraces",
     dict(wall="brick", colour=["red", "orange"], bond="flemish", brick=[30, 11], window="sash", panes=[1, 1],
          win=[0.36, 0.52], win_top=0.24, lintel="flat", lintel_colour=["cream", "portland"], sill_colour="cream",
          downpipe=True),
     dict(wall="brick", colour=["red", "orange"], bond="flemish", brick=[30, 11], layout=["door", "window"],
          window="sash", panes=[1, 1], g_win=[0.55, 0.6], lintel="flat", lintel_colour="cream", door_surround="cream"),
     ("slabs", "grey", [56, 56]),
     [street("ter_victorian_f", "ter_victorian_g", (2, 3), (2, 2), (0, 0), (1.5, 2.0), theme="bay terrace",
             bay=3.0, roof=[use("roof_gable", scale_x=True), use("chimney", p=0.7, at=2.6)],
             facade_modules=[use("bay_window", p=0.7, at=-0.6)], front=[use("railing", every=3.5)],
             kerb=[use("lamp_victorian", every=15.0), use("bin", every=9.0, p=0.4), CAR(0.55, 5.0)])],
     road="road_patched", slots={"roof": "roof_slate", "trim": "lantern"})

kind("ter_georgian", "terraces", "Georgian stock-brick terraces over stucco",
     dict(wall="brick", colour=["yellow", "buff"], bond="flemish", brick=[24, 8], joint=2, window="sash", panes=[3, 2],
          cols=3, win=[0.5, 0.64], win_top=0.14, lintel="soldier", lintel_px=12, sill_colour="portland",
          balcony=["rail", "none"], rail_colour="black"),
     dict(wall="render", colour=["white", "ivory"], groove=26, layout=["door", "window"], fanlight=True,
          window="sash", panes=[3, 2], g_win=[0.42, 0.62], door_surround="white", door_colour=["black", "navy", "green"]),
     ("slabs", "portland", [64, 44]),
     [street("ter_georgian_f", "ter_georgian_g", (3, 4), (2, 3), (0, 0), (2.2, 2.6), theme="georgian",
             storey=3.6, bay=2.6, roof=[use("roof_parapet", scale_x=True), use("chimney", p=0.4, at=0.0)],
             front=[use("railing", every=3.5)],
             kerb=[use("lamp_victorian", every=18.0), use("post_box", every=40.0, p=0.4, at=8.0), CAR(0.4, 5.0)])],
     road="road_tarmac", slots={"roof": "roof_slate", "trim": "lantern"})

kind("ter_cottage", "terraces", "workers' cottages on the pavement",
     dict(wall="brick", colour=["dark_brick", "brown"], bond="english", brick=[34, 12], window="casement", lights=2,
          transom=0, frame=["white", "cream", [40, 70, 50]], win=[0.44, 0.38], win_top=0.3, lintel="arch",
          lintel_colour="dark_brick", sill=False),
     dict(wall="brick", colour=["dark_brick", "brown"], bond="english", brick=[34, 12],
          layout=[["door", "window"], ["window", "door"]], window="casement", lights=2, transom=0, g_win=[0.55, 0.45],
          lintel="arch", lintel_colour="dark_brick", sill=False, door_surround=None,
          door_colour=[[30, 50, 90], [120, 20, 30], [20, 70, 40], [200, 200, 190]]),
     ("slabs", "dark_grey", [48, 48]),
     [street("ter_cottage_f", "ter_cottage_g", (2, 2), (2, 2), (0, 0), (0.0, 0.2), theme="cottages", storey=2.7,
             bay=2.4, depth=7.0, roof=[use("roof_gable", scale_x=True), use("chimney", p=0.9, at=2.0)],
             kerb=[use("wheelie_bin", every=5.0, p=0.5), use("telegraph_pole", every=30.0, p=0.6),
                   use("lamp_modern", every=25.0, p=0.8), CAR(0.75, 4.8)])],
     road="road_patched", slots={"roof": "roof_slate", "trim": "wood"})

kind("ter_mansion", "terraces", "red-brick mansion blocks with stone bands",
     dict(wall="brick", colour="red", bond="stretcher", brick=[28, 10], bands={"every": 7, "height": 2, "colour": "cream"},
          window="sash", panes=[1, 2], per_bay=2, win=[0.62, 0.46], win_top=0.26, lintel="flat", lintel_colour="cream",
          string="floor", string_colour="cream", balcony=["rail", "none"]),
     dict(wall="ashlar", colour=["cream", "portland"], course=28, block=[60, 100], rustic=True,
          layout=["window", "door", "window"], window="sash", panes=[1, 2], g_win=[0.65, 0.55], fanlight=True,
          door_surround="portland", door_colour=["black", "maroon"]),
     ("slabs", "grey", [64, 64]),
     [street("ter_mansion_f", "ter_mansion_g", (4, 6), (3, 5), (0, 0), (1.0, 1.6), theme="mansions", storey=3.3,
             depth=12.0, roof=[use("roof_steep", scale_x=True), use("chimney", p=0.8, at=2.0)],
             front=[use("railing", every=3.5)],
             kerb=[use("lamp_victorian", every=16.0), use("street_tree", every=10.0, p=0.7, scale=[1.1, 1.4]),
                   CAR(0.5, 5.0)])],
     road="road_tarmac", slots={"roof": "roof_slate", "trim": "lantern"})

kind("ter_stucco", "terraces", "Regency stucco terraces with porticos",
     dict(wall="render", colour=["white", "ivory", [230, 225, 212]], lines=[72, 36], window="sash", panes=[2, 3],
          win=[0.42, 0.62], win_top=0.18, lintel="cornice", lintel_colour="white", surround=8, surround_colour="white",
          balcony="rail", rail_colour="black"),
     dict(wall="render", colour=["white", "ivory"], groove=22, layout=["door", "window"], window="sash", panes=[2, 3],
          g_win=[0.45, 0.6], fanlight=False, door_surround="white", door_colour=["black", "navy"]),
     ("slabs", "portland", [72, 72]),
     [street("ter_stucco_f", "ter_stucco_g", (3, 4), (2, 3), (0, 0), (2.5, 3.0), theme="stucco", storey=3.6,
             roof=[use("roof_parapet", scale_x=True)], facade_modules=[use("portico", p=0.9)],
             front=[use("railing", every=3.5)],
             kerb=[use("lamp_victorian", every=18.0), use("post_box", every=40.0, p=0.3), CAR(0.45, 5.0)])],
     road="road_tarmac", slots={"roof": "concrete", "trim": "lantern"})

kind("ter_tudorbeth", "terraces", "Edwardian terraces, half-timbered gables over red brick",
     dict(wall="timber", colour=["oak", "black"], infill=["white", "cream"], pitch=40, stud=10, rails=2, braces=False,
          window="casement", lights=3, transom=0.3, frame="white", win=[0.7, 0.38], win_top=0.3),
     dict(wall="brick", colour=["red", "orange"], bond="stretcher", brick=[30, 11], layout=["door", "window"],
          window="casement", lights=3, transom=0.3, g_win=[0.7, 0.5], frame="white", lintel="flat",
          lintel_colour="white", door_surround="white"),
     ("herringbone", "red", 20),
     [street("ter_tudorbeth_f", "ter_tudorbeth_g", (2, 2), (2, 2), (0, 0), (3.0, 4.0), theme="edwardian",
             storey=3.0, bay=3.2, roof=[use("roof_steep", scale_x=True), use("chimney", p=0.6, at=-2.0)],
             facade_modules=[use("porch", p=0.5)], front=[use("garden_wall", every=3.0), use("hedge", every=3.0, p=0.4, y=1.2)],
             kerb=[use("lamp_modern", every=22.0), use("street_tree", every=12.0, p=0.5), CAR(0.5, 5.0)])],
     road="road_red", slots={"roof": "roof_clay", "trim": "lantern", "wall": "ter_tudorbeth_w"},
     wall=dict(wall="brick", colour="red", bond="stretcher", brick=[30, 11], window="none"))

# ------------------------------------------------------------------ college
kind("col_gothic", "college", "Perpendicular Gothic college ranges",
     dict(wall="ashlar", colour=["honey", [184, 160, 118]], course=22, block=[30, 60], joint=2, window="gothic",
          win=[0.34, 0.68], win_top=0.2, panes=[2, 4], frame=[[120, 110, 90]], glass="glass", sill_colour="honey",
          string="floor", string_colour="honey"),
     dict(wall="ashlar", colour=["honey", [184, 160, 118]], course=22, block=[30, 60], layout=["arch", "window"],
          pointed=True, window="gothic", g_win=[0.45, 0.7], frame=[[120, 110, 90]]),
     ("setts", "honey", [20, 14]),
     [street("col_gothic_f", "col_gothic_g", (2, 3), (2, 4), (0, 0), (0.0, 0.6), p=0.7, theme="gothic", storey=3.8,
             roof=[use("merlon", repeat=2.2)], facade_modules=[use("buttress", repeat=3.5, p=0.8)],
             kerb=[use("lamp_victorian", every=18.0, p=0.8), use("bollard_stone", every=6.0, p=0.4)]),
      open_block("col_gothic_og", p=0.3, theme="quad", interior=[use("oak", every=14.0, p=0.3, scale=[0.8, 1.1])],
                 front=[use("lawn_path", every=6.0)], kerb=[use("lamp_victorian", every=18.0, p=0.8)])],
     road="road_cobbles", slots={"roof": "stone", "trim": "stone"}, tint=0.1,
     extra={"col_gothic_og": ("surface", 1, {"kind": "stripes", "unit": 40})})

kind("col_tudor", "college", "Tudor diapered brick with stone-mullioned windows",
     dict(wall="brick", colour=["dark_brick", "red"], bond="english", brick=[30, 11], diaper="blue_brick", diaper_period=10,
          window="mullion", lights=3, transom=0.42, frame="honey", win=[0.64, 0.44], win_top=0.28, quoins=True,
          quoin_colour="honey"),
     dict(wall="brick", colour=["dark_brick", "red"], bond="english", brick=[30, 11], diaper="blue_brick", diaper_period=10,
          layout=[["cartdoor", "window"], ["window", "cartdoor"]], window="mullion", lights=2, transom=0, g_win=[0.55, 0.45],
          frame="honey", door_colour=[[90, 60, 40], [60, 40, 30]]),
     ("setts", "grey", [22, 16]),
     [street("col_tudor_f", "col_tudor_g", (2, 3), (2, 4), (0, 0), (0.0, 0.4), p=0.75, theme="tudor", storey=3.4,
             roof=[use("roof_steep", scale_x=True), use("chimney", p=0.8, at=1.5), use("chimney", p=0.6, at=-1.5)],
             kerb=[use("lamp_victorian", every=18.0, p=0.8), use("gate_piers", every=40.0, p=0.4, at=12.0)]),
      open_block("col_tudor_og", p=0.25, theme="court", interior=[use("topiary", every=10.0, p=0.4)],
                 front=[use("gate_piers", every=30.0, p=0.6), use("garden_wall", every=3.0, p=0.9)],
                 kerb=[use("lamp_victorian", every=18.0, p=0.8)])],
     road="road_cobbles", slots={"roof": "roof_brown", "trim": "stone", "wall": "col_tudor_w"},
     wall=dict(wall="brick", colour="dark_brick", bond="english", brick=[30, 11], window="none"),
     extra={"col_tudor_og": ("surface", 1, {"kind": "stripes", "unit": 28, "colour": [[70, 115, 45]]})})

kind("col_cloister", "college", "rubble-stone cloisters with lancets",
     dict(wall="rubble", colour=["grey", [160, 150, 130]], stone=[12, 26], window="gothic", per_bay=2, win=[0.22, 0.5],
          win_top=0.26, panes=[1, 3], tracery=False, frame=[[110, 105, 95]], sill=False, rise=0.35),
     dict(wall="rubble", colour=["grey", [160, 150, 130]], stone=[12, 26], layout=["arch", "arch", "arch", "arch"],
          pier=0.3, plinth=30, plinth_colour=[[150, 145, 135]]),
     ("slabs", "grey", [40, 80]),
     [street("col_cloister_f", "col_cloister_g", (2, 2), (3, 5), (0, 0), (0.0, 0.3), p=0.7, theme="cloister",
             storey=3.6, roof=[use("roof_steep", scale_x=True)], facade_modules=[use("buttress", repeat=5.0, p=0.6)],
             kerb=[use("bollard_stone", every=5.0, p=0.6), use("lamp_victorian", every=22.0, p=0.6)]),
      open_block("col_cloister_og", p=0.3, theme="garth", interior=[use("conifer", every=12.0, p=0.3)],
                 centre=[use("statue")], front=[use("lawn_path", every=6.0)])],
     road="road_cobbles", slots={"roof": "roof_slate", "trim": "stone"}, tint=0.1,
     extra={"col_cloister_og": ("grass", 1, {})})

kind("col_classical", "college", "classical Portland-stone college with pediments",
     dict(wall="ashlar", colour=["portland", "white"], course=48, block=[100, 180], joint=2, window="sash", panes=[3, 3],
          win=[0.38, 0.6], win_top=0.22, frame="white", lintel="pediment", lintel_colour="portland", lintel_px=18,
          pilasters=34, pilaster_colour="portland", string="sill", string_colour="portland"),
     dict(wall="ashlar", colour=["portland", "white"], course=36, block=[90, 150], rustic=True,
          layout=["window", "door", "window"], window="arched", panes=[2, 3], g_win=[0.5, 0.66], fanlight=True,
          door_surround="portland", door_colour=["black", "navy"]),
     ("slabs", "portland", [80, 80]),
     [street("col_classical_f", "col_classical_g", (3, 4), (3, 5), (0, 0), (1.0, 3.0), p=0.7, theme="classical",
             storey=4.2, roof=[use("balustrade", repeat=1.2)],
             front=[use("railing", every=3.5, p=0.6)],
             kerb=[use("lamp_victorian", every=16.0), use("bollard_stone", every=4.5, p=0.5)]),
      open_block("col_classical_og", p=0.3, theme="court", centre=[use("statue")],
                 front=[use("railing", every=3.5), use("gate_piers", every=30.0, p=0.5)],
                 kerb=[use("lamp_victorian", every=16.0)])],
     road="road_tarmac", slots={"roof": "stone", "trim": "stone"}, tint=0.08,
     extra={"col_classical_og": ("paving", 1, {"kind": "gravel"})})

kind("col_polychrome", "college", "Victorian Gothic polychrome brick",
     dict(wall="brick", colour=["buff", "yellow"], bond="stretcher", brick=[28, 10],
          bands={"every": 6, "height": 2, "colour": ["red", "dark_brick"]}, window="gothic", per_bay=2, win=[0.66, 0.56],
          win_top=0.22, panes=[1, 3], frame=[[240, 236, 228]], sill_colour="portland", rise=0.4),
     dict(wall="brick", colour=["buff", "yellow"], bond="stretcher", brick=[28, 10],
          bands={"every": 6, "height": 2, "colour": ["red", "dark_brick"]}, layout=["window", "arch", "window"],
          pointed=True, window="gothic", panes=[1, 3], g_win=[0.6, 0.62], frame=[[240, 236, 228]], rise=0.4),
     ("block", "red", [36, 18]),
     [street("col_polychrome_f", "col_polychrome_g", (3, 4), (2, 4), (0, 0), (0.5, 2.0), p=0.8, theme="polychrome",
             storey=3.6, roof=[use("roof_steep", scale_x=True), use("chimney", p=0.5, at=2.0)],
             front=[use("railing", every=3.5, p=0.7)],
             kerb=[use("lamp_victorian", every=16.0), use("street_tree", every=14.0, p=0.4)]),
      open_block("col_polychrome_og", p=0.2, theme="lawn", interior=[use("street_tree", every=12.0, p=0.4)],
                 front=[use("railing", every=3.5)])],
     road="road_tarmac", slots={"roof": "roof_slate", "trim": "stone", "wall": "col_polychrome_w"},
     wall=dict(wall="brick", colour="buff", brick=[28, 10], bands={"every": 6, "height": 2, "colour": "red"}, window="none"),
     extra={"col_polychrome_og": ("surface", 1, {"kind": "stripes", "unit": 64})})

kind("col_modern", "college", "1960s concrete college with vertical fins",
     dict(wall="panels", colour=["concrete", "portland"], finish="aggregate", panel=[128, 256], joint=3, window="square",
          per_bay=3, win=[0.55, 0.76], win_top=0.1, frame="bronze", frame_px=4, sill=False, fins=18,
          fin_colour=["portland", "concrete"], string="floor", string_colour="concrete"),
     dict(wall="panels", colour=["concrete", "portland"], finish="aggregate", panel=[128, 256],
          layout=[["glass", "column", "glass"], ["column", "glass", "column"]], column_colour="concrete", column_w=0.18,
          frame="bronze", mullion_px=40),
     ("block", "charcoal", [40, 20]),
     [street("col_modern_f", "col_modern_g", (3, 5), (4, 7), (0, 6.0), (3.0, 6.0), p=0.75, theme="modern college",
             storey=3.4, depth=12.0, roof=[use("roof_parapet", scale_x=True)],
             front=[use("bike_rack", every=9.0, p=0.5, y=2.0)],
             kerb=[use("lamp_column", every=20.0), use("bollard_concrete", every=5.0, p=0.5), CAR(0.15)]),
      open_block("col_modern_og", p=0.25, theme="piazza", interior=[use("planter_box", every=9.0, p=0.5)],
                 kerb=[use("lamp_column", every=20.0)])],
     road="road_tarmac", slots={"roof": "concrete", "trim": "concrete"}, tint=0.08,
     extra={"col_modern_og": ("surface", 1, {"kind": "slabs", "colour": "concrete", "unit": [48, 96]})})

# ------------------------------------------------------------------ suburban
kind("sub_pebbledash", "suburban", "pebbledashed semis with uPVC casements",
     dict(wall="render", colour=["cream", [215, 210, 195], [200, 195, 180]], finish="pebbledash", window="casement",
          lights=3, transom=0.3, frame="white", win=[0.72, 0.4], win_top=0.3, sill_colour="white"),
     dict(wall="render", colour=["cream", [215, 210, 195]], finish="pebbledash",
          layout=[["door", "garage"], ["door", "window"]], window="casement", lights=3, transom=0.3, frame="white",
          g_win=[0.8, 0.45], sill_colour="white", door_surround="white", garage="panels"),
     ("slabs", "grey", [48, 48]),
     [street("sub_pebbledash_f", "sub_pebbledash_g", (2, 2), (2, 3), (2.5, 5.0), (5.0, 7.0), p=0.9, theme="semis",
             storey=2.7, bay=3.2, roof=[use("roof_gable", scale_x=True), use("chimney", p=0.5, at=-1.5)],
             facade_modules=[use("porch", p=0.6)],
             front=[use("hedge", every=3.0, p=0.85), use("shrub", every=4.0, p=0.5, y=3.0, scale=[0.8, 1.4])],
             kerb=[use("lamp_modern", every=25.0, p=0.8), use("telegraph_pole", every=35.0, p=0.6), CAR(0.3, 6.0)]),
      open_block("grass", p=0.1, theme="green", interior=[use("street_tree", every=10.0, p=0.4)],
                 front=[use("hedge", every=3.0, p=0.9)])],
     road="road_tarmac", slots={"roof": "roof_clay", "trim": "lantern", "wall": "sub_pebbledash_w"},
     wall=dict(wall="render", colour="cream", finish="pebbledash", window="none"))

kind("sub_bungalow", "suburban", "rendered bungalows with picture windows and low walls",
     dict(wall="render", colour=["white", "pink", "sage", "cream"], finish="smooth", window="square", panes=[3, 1],
          frame="white", win=[0.8, 0.4], win_top=0.3),
     dict(wall="render", colour=["white", "pink", "sage", "cream"], finish="smooth",
          layout=[["window", "door", "window"]], window="square", panes=[3, 1], frame=["white", "timber"],
          g_win=[0.88, 0.46], g_win_top=0.22, door_surround=None, door_colour=["timber", "white", "navy"], plinth=28,
          plinth_colour=["red", "brown"], box=True),
     ("block", [170, 160, 140], [30, 15]),
     [street("sub_bungalow_f", "sub_bungalow_g", (1, 1), (3, 4), (2.0, 4.0), (4.0, 5.5), p=0.9, theme="bungalows",
             storey=2.8, bay=3.2, roof=[use("roof_gable", scale_x=True)],
             front=[use("garden_wall", every=3.0, p=0.9), use("flower_bed", every=7.0, p=0.6, y=2.0)],
             kerb=[use("lamp_modern", every=28.0, p=0.8), use("wheelie_bin", every=12.0, p=0.3), CAR(0.3, 6.5)]),
      open_block("grass", p=0.1, theme="green", interior=[use("shrub", every=8.0, p=0.5)])],
     road="road_tarmac", slots={"roof": "roof_brown", "trim": "concrete", "wall": "sub_bungalow_w"},
     wall=dict(wall="brick", colour="red", brick=[30, 11], window="none"))

kind("sub_clapboard", "suburban", "weatherboarded houses with shutters and picket fences",
     dict(wall="boards", colour=["white", "sky", "sage", [230, 220, 190]], pitch=16, window="sash", panes=[3, 2],
          win=[0.34, 0.52], win_top=0.22, frame="white", shutters=True,
          shutter_colour=["navy", "green", "charcoal", "maroon"], sill_colour="white"),
     dict(wall="boards", colour=["white", "sky", "sage"], pitch=16, layout=["window", "door", "window"], window="sash",
          panes=[3, 2], g_win=[0.42, 0.55], frame="white", shutters=True, shutter_colour=["navy", "green", "charcoal"],
          door_surround="white", door_colour=["maroon", "navy", "black"]),
     ("slabs", "concrete", [40, 60]),
     [street("sub_clapboard_f", "sub_clapboard_g", (2, 2), (3, 3), (4.0, 7.0), (6.0, 8.0), p=0.9, theme="clapboard",
             storey=3.0, bay=3.0, roof=[use("roof_gable", scale_x=True)], facade_modules=[use("porch", p=0.7)],
             front=[use("picket_fence", every=3.0, p=0.95), use("shrub", every=5.0, p=0.4, y=2.5)],
             kerb=[use("telegraph_pole", every=25.0, p=0.8), use("street_tree", every=12.0, p=0.5), CAR(0.25, 6.5)]),
      open_block("grass", p=0.1, theme="green", interior=[use("oak", every=14.0, p=0.4)],
                 front=[use("picket_fence", every=3.0)])],
     road="road_tarmac", slots={"roof": "roof_slate", "trim": "lantern"}, tint=0.12)

kind("sub_newbuild", "suburban", "new-build estate: tile-hung upper floors, buff brick and garages",
     dict(wall="tiles", colour=["terracotta", "brown"], tile=[18, 10], shape="scallop", window="casement", lights=2,
          transom=0, frame=["charcoal", "white"], win=[0.56, 0.36], win_top=0.32, sill=False),
     dict(wall="brick", colour=["buff", "yellow"], bond="stretcher", brick=[32, 11],
          layout=[["garage", "door"], ["door", "garage"]], garage="ribbed", door_surround=None,
          door_colour=["charcoal", "white", "navy"], lintel="soldier", lintel_px=12),
     ("block", "charcoal", [28, 14]),
     [street("sub_newbuild_f", "sub_newbuild_g", (2, 2), (2, 2), (1.5, 3.0), (6.0, 8.0), p=1.0, theme="estate",
             storey=2.6, bay=3.4, roof=[use("roof_gable", scale_x=True)],
             front=[use("shrub", every=6.0, p=0.4, y=1.0, scale=[0.6, 0.9])],
             kerb=[use("lamp_modern", every=22.0), use("wheelie_bin", every=8.0, p=0.4), CAR(0.55, 5.5)])],
     road="road_tarmac", slots={"roof": "roof_brown", "trim": "lantern"})

kind("sub_flint", "suburban", "flint cottages with brick dressings",
     dict(wall="flint", lacing=170, brick_colour="red", window="casement", lights=2, transom=0,
          frame=["white", [40, 70, 50]], win=[0.42, 0.36], win_top=0.3, lintel="soldier", lintel_px=14, quoins=True,
          quoin_colour="red", sill=False),
     dict(wall="flint", lacing=0, layout=[["door", "window"], ["window", "door"]], window="casement", lights=2, transom=0,
          g_win=[0.5, 0.42], frame="white", lintel="soldier", lintel_px=14, quoins=True, door_surround=None,
          door_colour=[[30, 50, 90], [120, 20, 30], [20, 70, 40]]),
     ("surface_resin", None, None),
     [street("sub_flint_f", "sub_flint_g", (1, 2), (2, 3), (2.0, 5.0), (3.0, 6.0), p=0.9, theme="flint cottages",
             storey=2.6, bay=3.0, depth=7.0, roof=[use("roof_steep", scale_x=True), use("chimney", p=0.7, at=2.0)],
             front=[use("garden_wall", every=3.0, p=0.7), use("flower_bed", every=6.0, p=0.5, y=2.0)],
             kerb=[use("telegraph_pole", every=30.0, p=0.6), CAR(0.2, 7.0)]),
      open_block("grass", p=0.1, theme="green", interior=[use("oak", every=14.0, p=0.5)])],
     road="road_patched", slots={"roof": "roof_clay", "trim": "lantern", "wall": "sub_flint_w"},
     wall=dict(wall="flint", window="none"))

kind("sub_villa", "suburban", "detached red-brick villas with hipped roofs and bays",
     dict(wall="brick", colour=["red", "orange"], bond="stretcher", brick=[30, 11], window="casement", lights=2,
          transom=0.35, frame="white", win=[0.5, 0.42], win_top=0.28, lintel="flat", lintel_colour="white",
          string="floor", string_colour="white", shutters=False),
     dict(wall="brick", colour=["red", "orange"], bond="stretcher", brick=[30, 11],
          layout=[["window", "door_glazed", "window"]], window="casement", lights=4, transom=0.35, g_win=[0.85, 0.5],
          frame="white", lintel="flat", lintel_colour="white"),
     ("herringbone", "grey", 22),
     [street("sub_villa_f", "sub_villa_g", (2, 2), (3, 3), (6.0, 10.0), (6.0, 8.0), p=1.0, theme="villas",
             storey=3.0, bay=3.4, depth=9.0, roof=[use("roof_steep", scale_x=True), use("chimney", p=0.5, at=2.5)],
             facade_modules=[use("bay_window", p=0.5, at=-1.5)],
             front=[use("conifer", every=6.0, p=0.5, y=2.0, scale=[0.5, 0.7]), use("gate_piers", every=20.0, p=0.5)],
             kerb=[use("lamp_victorian", every=22.0), use("bollard_stone", every=12.0, p=0.4), CAR(0.15, 7.0)])],
     road="road_tarmac", slots={"roof": "roof_clay", "trim": "lantern"})

# ------------------------------------------------------------------ docks
kind("dock_shed", "docks", "corrugated dock sheds with high strip windows",
     dict(wall="ribs", colour=["sky", "green", "grey", "red", "cream"], pitch=14, profile="sine", sheet=0, window="square",
          per_bay=3, win=[0.6, 0.16], win_top=0.12, frame="charcoal", sill=False, sign=0.5, downpipe=True),
     dict(wall="ribs", colour=["sky", "green", "grey", "red"], pitch=14, layout=["roller", "door_glazed"], hazard=True,
          roller_h=0.82, frame="charcoal"),
     ("slabs", "concrete", [96, 64]),
     [street("dock_shed_f", "dock_shed_g", (2, 3), (4, 6), (0.0, 3.0), (6.0, 9.0), p=0.8, theme="sheds", storey=4.5,
             depth=12.0, roof=[use("roof_parapet", scale_x=True)], facade_modules=[use("loading_canopy", p=0.5, scale_x=True)],
             front=[use("palisade", every=3.0, p=0.8), use("container_stack", every=16.0, p=0.5, y=0.5),
                    use("crates", every=7.0, p=0.4, y=3.5)],
             kerb=[use("floodlight", every=20.0), use("mooring_bollard", every=6.0, p=0.5), VAN(0.3)]),
      open_block("concrete", p=0.2, theme="quay", interior=[use("container_stack", every=15.0, p=0.7)],
                 centre=[use("crane")], front=[use("palisade", every=3.0)],
                 kerb=[use("floodlight", every=20.0), use("mooring_bollard", every=5.0, p=0.7)])],
     road="road_slabs", slots={"roof": "metal_grey", "trim": "metal_grey"})

kind("dock_brickwh", "docks", "Victorian brick warehouses with loading doors",
     dict(wall="brick", colour=["yellow", "buff", "brown"], bond="english", brick=[34, 12], window="square",
          panes=[2, 2], per_bay=3, rows=3, win=[0.52, 0.46], win_top=0.28, frame=["black", "white"], frame_px=4,
          lintel="arch", lintel_colour="dark_brick", sill_colour="grey", alt_window="loading", alt_every=3),
     dict(wall="brick", colour=["yellow", "buff", "brown"], bond="english", brick=[34, 12],
          layout=[["cartdoor", "cartdoor"], ["cartdoor", "window", "cartdoor"]], window="square", panes=[2, 2],
          g_win=[0.6, 0.4], frame="black", lintel="arch", lintel_colour="dark_brick", rise=0.3),
     ("setts", "dark_grey", [22, 16]),
     [street("dock_brickwh_f", "dock_brickwh_g", (4, 6), (3, 5), (0, 0), (0.0, 0.5), p=0.85, theme="warehouses", storey=3.2,
             depth=12.0, roof=[use("roof_parapet", scale_x=True)],
             kerb=[use("mooring_bollard", every=5.0, p=0.6), use("lamp_victorian", every=20.0), VAN(0.3, 10.0)]),
      open_block("setts", p=0.15, theme="wharf", interior=[use("crates", every=8.0, p=0.6)], centre=[use("crane")],
                 kerb=[use("mooring_bollard", every=4.0, p=0.8)])],
     road="road_cobbles", slots={"roof": "roof_slate", "trim": "metal_black"})

kind("dock_boxclad", "docks", "logistics sheds in horizontal box-profile cladding with roller doors",
     dict(wall="ribs", colour=["silver", "grey", [90, 110, 130]], pitch=26, profile="trapezoid", orient="h", sheet=128,
          window="none", sign=0.9),
     dict(wall="ribs", colour=["silver", "grey", [90, 110, 130]], pitch=26, profile="trapezoid", orient="h",
          layout=[["roller", "roller", "door_glazed"], ["roller", "roller", "roller"]], hazard=True, roller_h=0.85,
          frame="charcoal"),
     ("slabs", "concrete", [128, 128]),
     [street("dock_boxclad_f", "dock_boxclad_g", (2, 2), (6, 9), (4.0, 8.0), (8.0, 12.0), p=0.75, theme="logistics",
             storey=5.0, depth=16.0, roof=[use("roof_parapet", scale_x=True)],
             front=[use("chain_fence", every=3.0, p=0.9), use("trailer", every=18.0, p=0.5, y=4.0)],
             kerb=[use("lamp_column", every=24.0), use("billboard", every=45.0, p=0.4), VAN(0.35, 10.0)]),
      open_block("concrete", p=0.25, theme="lorry park", interior=[use("trailer", every=12.0, p=0.6)],
                 front=[use("chain_fence", every=3.0)], kerb=[use("lamp_column", every=24.0)])],
     road="road_tarmac", slots={"roof": "metal_grey", "trim": "metal_grey"}, tint=0.1)

kind("dock_mill", "docks", "brick mills with big steel-framed windows and chimneys",
     dict(wall="brick", colour=["red", "dark_brick"], bond="garden", brick=[28, 10], window="industrial", panes=[4, 5],
          win=[0.62, 0.62], win_top=0.18, frame="charcoal", lintel="arch", lintel_colour=["dark_brick", "cream"],
          sill_colour="grey", pilasters=28, pilaster_colour="dark_brick", string="floor", string_colour="cream"),
     dict(wall="brick", colour=["red", "dark_brick"], bond="garden", brick=[28, 10],
          layout=[["window", "door", "window"], ["window", "window", "roller"]], window="industrial", panes=[4, 4],
          g_win=[0.7, 0.55], frame="charcoal", lintel="arch", lintel_colour="dark_brick", door_surround=None,
          door_colour=["green", "navy"]),
     ("slabs", "dark_grey", [64, 64]),
     [street("dock_mill_f", "dock_mill_g", (3, 5), (4, 7), (0, 2.0), (1.0, 3.0), p=0.85, theme="mills", storey=4.0,
             depth=14.0, roof=[use("roof_gable", scale_x=True), use("mill_chimney", p=0.35, at=0.0)],
             front=[use("railing", every=3.5, p=0.5)],
             kerb=[use("lamp_column", every=20.0), use("bollard", every=5.0, p=0.5), VAN(0.25), CAR(0.2)]),
      open_block("concrete", p=0.15, theme="mill yard", interior=[use("crates", every=9.0, p=0.5)],
                 front=[use("palisade", every=3.0)], kerb=[use("lamp_column", every=20.0)])],
     road="road_patched", slots={"roof": "roof_slate", "trim": "metal_black", "wall": "dock_mill_w"},
     wall=dict(wall="brick", colour="red", bond="garden", brick=[28, 10], window="none"))

kind("dock_coldstore", "docks", "windowless cold stores in vertical insulated panels with loading docks",
     dict(wall="panels", colour=["white", "silver", [210, 215, 220]], panel=[56, 512], joint=2, finish="metal",
          window="none", sign=1.0),
     dict(wall="panels", colour=["white", "silver"], panel=[56, 512], joint=2, finish="metal",
          layout=[["dock", "dock"], ["dock", "vent"]], plinth=30, plinth_colour="concrete"),
     ("slabs", "concrete", [64, 128]),
     [street("dock_coldstore_f", "dock_coldstore_g", (2, 3), (5, 8), (2.0, 6.0), (6.0, 10.0), p=0.8, theme="cold stores",
             storey=4.5, depth=16.0, roof=[use("roof_parapet", scale_x=True), use("roof_plant", scale_x=True, p=0.5)],
             front=[use("palisade", every=3.0, p=0.9), use("bollard", every=4.0, p=0.5, y=2.0)],
             kerb=[use("floodlight", every=22.0), VAN(0.4, 9.0)]),
      open_block("concrete", p=0.2, theme="yard", interior=[use("trailer", every=13.0, p=0.5)],
                 front=[use("palisade", every=3.0)], kerb=[use("floodlight", every=22.0)])],
     road="road_tarmac", slots={"roof": "metal_grey", "trim": "metal_grey"}, tint=0.08)

kind("dock_boatyard", "docks", "tarred weatherboard boat sheds",
     dict(wall="boards", colour=["black", "charcoal", [70, 50, 40]], orient="v", pitch=24, window="square", panes=[3, 2],
          per_bay=1, win=[0.46, 0.3], win_top=0.3, frame="white", frame_px=5, sill=False),
     dict(wall="boards", colour=["black", "charcoal", [70, 50, 40]], orient="v", pitch=24,
          layout=[["cartdoor", "door"], ["door", "cartdoor"]], rise=0.02, door_surround=None,
          door_colour=["white", "sky", "green"]),
     ("deck", "timber", 18),
     [street("dock_boatyard_f", "dock_boatyard_g", (2, 2), (2, 4), (2.0, 6.0), (3.0, 6.0), p=0.7, theme="boat sheds",
             storey=3.6, depth=10.0, roof=[use("roof_steep", scale_x=True)],
             front=[use("post_rail", every=3.0, p=0.6), use("crates", every=9.0, p=0.3, y=2.0)],
             kerb=[use("mooring_bollard", every=4.0, p=0.7), use("lamp_victorian", every=24.0, p=0.6)]),
      open_block("water", p=0.3, theme="harbour", interior=[use("mooring_bollard", every=9.0, p=0.3)],
                 front=[use("railing", every=3.5)], kerb=[use("mooring_bollard", every=4.0, p=0.8)])],
     road="road_patched", slots={"roof": "roof_slate", "trim": "wood"})

# ------------------------------------------------------------------ market
kind("mkt_timber", "market", "timber-framed shops with jettied upper floors",
     dict(wall="timber", colour=["oak", "black"], infill=["ivory", "cream"], pitch=60, stud=14, rails=2, braces=True,
          window="mullion", lights=3, transom=0, frame="oak", win=[0.5, 0.34], win_top=0.32, hood=False, sill=False),
     dict(wall="timber", colour=["oak", "black"], infill=["ivory", "cream"], pitch=60, stud=14, rails=1, braces=False,
          layout=[["shop", "shop"]], fascia="shop", shop_bars=2, shop_colour=["oak", "maroon", "green"]),
     ("setts", "grey", [18, 14]),
     [street("mkt_timber_f", "mkt_timber_g", (2, 3), (1, 2), (0, 0), (0.0, 0.3), p=0.85, theme="timber shops",
             storey=3.0, roof=[use("roof_steep", scale_x=True)],
             facade_modules=[use("jetty", p=0.6, scale_x=True), use("hanging_sign", p=0.5, at=1.2)],
             kerb=[use("lamp_victorian", every=14.0), use("bollard_stone", every=4.0, p=0.5), CAR(0.2)]),
      open_block("setts", p=0.15, theme="market place", interior=[use("market_stall", every=6.0, p=0.75)],
                 centre=[use("statue")], front=[use("market_stall", every=5.0, p=0.7, y=3.0)],
                 kerb=[use("lamp_victorian", every=14.0)])],
     road="road_cobbles", slots={"roof": "roof_brown", "trim": "wood"})

kind("mkt_georgian", "market", "colour-washed Georgian high street with classic shopfronts",
     dict(wall="render", colour=["pink", "sage", "sky", "cream", "mustard"], finish="smooth", window="sash", panes=[2, 2],
          win=[0.4, 0.52], win_top=0.24, frame="white", surround=7, surround_colour="white", lintel="none",
          string="floor", string_colour="white"),
     dict(wall="render", colour=["pink", "sage", "sky", "cream"], finish="smooth", layout=[["shop", "door_glazed", "shop"]],
          shop_colour=["navy", "green", "maroon", "black"], shop_bars=1, riser=60, fascia="shop", fascia_px=40,
          fascia_colour=["navy", "green", "maroon", "black"], frame="black"),
     ("slabs", [180, 176, 165], [60, 40]),
     [street("mkt_georgian_f", "mkt_georgian_g", (3, 3), (2, 3), (0, 0), (0.0, 0.3), p=0.85, theme="high street",
             storey=3.2, roof=[use("roof_gable", scale_x=True), use("chimney", p=0.5, at=2.0)],
             facade_modules=[use("hanging_sign", p=0.3, at=1.0)],
             kerb=[use("lamp_victorian", every=16.0), use("post_box", every=35.0, p=0.4, at=6.0), use("bench", every=18.0, p=0.3),
                   CAR(0.35)]),
      open_block("paving", p=0.15, theme="square", centre=[use("street_clock")], front=[use("bench", every=8.0, p=0.5)],
                 kerb=[use("lamp_victorian", every=16.0)])],
     road="road_tarmac", slots={"roof": "roof_slate", "trim": "lantern"})

kind("mkt_arcade", "market", "arcaded stone market halls",
     dict(wall="ashlar", colour=["honey", "sand"], course=30, block=[60, 120], window="square", panes=[2, 2], per_bay=2,
          win=[0.5, 0.36], win_top=0.3, frame="white", frame_px=5, lintel="flat", lintel_colour="sand", lintel_px=10),
     dict(wall="ashlar", colour=["honey", "sand"], course=30, block=[60, 120], layout=["arch", "arch"], pier=0.24,
          fascia="none"),
     ("setts", "honey", [24, 16]),
     [street("mkt_arcade_f", "mkt_arcade_g", (2, 3), (2, 4), (0, 0), (0.0, 0.3), p=0.75, theme="arcades", storey=3.8,
             roof=[use("roof_steep", scale_x=True)],
             kerb=[use("bollard_stone", every=3.5, p=0.8), use("street_clock", every=40.0, p=0.4, at=10.0),
                   use("lamp_victorian", every=16.0)]),
      open_block("setts", p=0.25, theme="market square", interior=[use("market_stall", every=6.0, p=0.8)],
                 centre=[use("fountain")], front=[use("market_stall", every=5.0, p=0.6, y=3.0)],
                 kerb=[use("bollard_stone", every=3.5, p=0.8)])],
     road="road_cobbles", slots={"roof": "roof_clay", "trim": "stone"}, tint=0.1)

kind("mkt_victorian", "market", "Victorian brick shopping parades with awnings",
     dict(wall="brick", colour=["red", "orange"], bond="stretcher", brick=[28, 10],
          bands={"every": 9, "height": 1, "colour": "cream"}, window="arched", per_bay=2, win=[0.56, 0.58], win_top=0.2,
          panes=[1, 2], frame="white", lintel="hood", lintel_colour="cream", sill_colour="cream"),
     dict(wall="brick", colour=["red", "orange"], bond="stretcher", brick=[28, 10], layout=[["shop", "shop"]],
          shop_colour=["charcoal", "maroon", "green", "navy"], riser=36, fascia="shop", fascia_px=50,
          fascia_colour=[[20, 30, 80], [150, 20, 30], [20, 90, 50], [20, 20, 20], [230, 200, 40]]),
     ("slabs", "grey", [56, 40]),
     [street("mkt_victorian_f", "mkt_victorian_g", (3, 3), (2, 2), (0, 0), (0.0, 0.2), p=0.9, theme="parade",
             storey=3.3, bay=3.3, roof=[use("roof_gable", scale_x=True), use("chimney", p=0.6, at=2.5)],
             facade_modules=[use("awning", p=0.75, scale_x=True)],
             kerb=[use("lamp_victorian", every=14.0), use("phone_box", every=35.0, p=0.4, at=5.0), use("bin", every=14.0, p=0.4),
                   CAR(0.4)]),
      open_block("paving", p=0.1, theme="square", front=[use("bench", every=8.0, p=0.5)])],
     road="road_tarmac", slots={"roof": "roof_slate", "trim": "wood"})

kind("mkt_precinct", "market", "1960s pedestrian shopping precinct",
     dict(wall="panels", colour=["concrete", [170, 160, 140]], finish="aggregate", panel=[128, 64], joint=3, window="ribbon",
          win=[1.0, 0.36], win_top=0.32, mullion_px=56, frame=["bronze", "charcoal"], sill=False),
     dict(wall="panels", colour="concrete", finish="aggregate", panel=[128, 64],
          layout=[["shop", "roller", "shop"], ["shop", "shop", "roller"]], roller_colour="silver", riser=20,
          fascia="shop", fascia_px=36, shop_colour=["silver", "charcoal"], fascia_colour=[[240, 240, 235], [200, 30, 40], [20, 60, 140]]),
     ("herringbone", "grey", 18),
     [street("mkt_precinct_f", "mkt_precinct_g", (2, 3), (4, 6), (0, 0), (0.0, 0.5), p=0.85, theme="precinct", storey=3.6,
             depth=12.0, roof=[use("roof_parapet", scale_x=True)],
             facade_modules=[use("precinct_canopy", p=0.9, scale_x=True)],
             kerb=[use("planter_box", every=9.0, p=0.6), use("bench", every=11.0, p=0.5), use("bin", every=8.0, p=0.6),
                   use("lamp_column", every=18.0)]),
      open_block("mkt_precinct_og", p=0.15, theme="piazza", interior=[use("planter_box", every=7.0, p=0.6)],
                 front=[use("bench", every=6.0, p=0.6)], kerb=[use("lamp_column", every=18.0)])],
     road="road_patched", slots={"roof": "concrete", "trim": "concrete"}, tint=0.1,
     extra={"mkt_precinct_og": ("surface", 1, {"kind": "block", "colour": "buff", "unit": [40, 20]})})

kind("mkt_slatehung", "market", "slate-hung hill-town shops with bow windows",
     dict(wall="tiles", colour=["slate", "dark_grey"], tile=[22, 12], shape="square", window="sash", panes=[2, 2],
          win=[0.36, 0.46], win_top=0.26, frame="white", surround=6, surround_colour="white", sill_colour="white"),
     dict(wall="render", colour=["white", "cream"], finish="roughcast", layout=[["shop", "door"], ["door", "shop"]],
          shop_colour=["green", "navy", "maroon"], shop_bars=3, riser=70, door_surround="white", fascia="shop",
          fascia_px=34, fascia_colour=["white", "cream"]),
     ("slabs", "slate", [44, 44]),
     [street("mkt_slatehung_f", "mkt_slatehung_g", (2, 3), (1, 2), (0, 0), (0.0, 0.3), p=0.85, theme="hill town",
             storey=2.9, bay=3.2, roof=[use("roof_steep", scale_x=True), use("chimney", p=0.7, at=2.0)],
             facade_modules=[use("hanging_sign", p=0.4, at=1.0)],
             kerb=[use("lamp_victorian", every=18.0), use("bench", every=20.0, p=0.3), CAR(0.25)]),
      open_block("setts", p=0.15, theme="market place", interior=[use("market_stall", every=7.0, p=0.6)],
                 kerb=[use("lamp_victorian", every=18.0)])],
     road="road_cobbles", slots={"roof": "roof_slate", "trim": "lantern"})

# ------------------------------------------------------------------ parkland
def lodge(name, facade, ground, **kw):
    return street(facade, ground, (1, 2), (2, 2), (8.0, 14.0), (4.0, 6.0), p=kw.pop("p", 0.1), theme=kw.pop("theme", "lodges"),
                  storey=3.0, depth=7.0, **kw)


kind("park_lawns", "parkland", "municipal park: striped lawns, oaks and a bandstand",
     dict(wall="brick", colour="brown", bond="flemish", brick=[30, 11], window="casement", lights=2, transom=0.3,
          frame="white", win=[0.5, 0.42]),
     dict(wall="brick", colour="brown", bond="flemish", brick=[30, 11], layout=["door", "window"], window="casement",
          lights=2, transom=0.3, g_win=[0.55, 0.5], frame="white", door_surround="white"),
     ("slabs", "grey", [56, 56]),
     [open_block("park_lawns_og", p=0.9, theme="park",
                 interior=[use("oak", every=12.0, p=0.5, scale=[0.8, 1.3]), use("street_tree", every=14.0, p=0.3)],
                 centre=[use("pavilion")],
                 front=[use("bench", every=10.0, p=0.6, y=3.0), use("lawn_path", every=6.0, p=0.6),
                        use("flower_bed", every=12.0, p=0.4, y=2.0)],
                 kerb=[use("lamp_victorian", every=20.0, p=0.8), use("bin", every=20.0, p=0.4)]),
      lodge("park_lawns", "park_lawns_f", "park_lawns_g", roof=[use("roof_steep", scale_x=True)],
            front=[use("hedge", every=3.0, p=0.8)], kerb=[use("lamp_victorian", every=20.0, p=0.7)])],
     slots={"roof": "roof_slate", "trim": "wood"}, tint=0.2,
     extra={"park_lawns_og": ("surface", 1, {"kind": "stripes", "unit": 56})})

kind("park_woodland", "parkland", "woodland with meadow and post-and-rail fences",
     dict(wall="boards", colour=["timber", [120, 90, 60]], orient="v", pitch=30, window="square", panes=[2, 2],
          frame="white", win=[0.4, 0.36]),
     dict(wall="boards", colour=["timber", [120, 90, 60]], orient="v", pitch=30, layout=["window", "door"],
          window="square", panes=[2, 2], g_win=[0.5, 0.4], frame="white", door_surround=None),
     ("resin", "brown", None),
     [open_block("park_woodland_og", p=0.92, theme="woodland",
                 interior=[use("oak", every=8.0, p=0.65, scale=[0.8, 1.4]), use("conifer", every=9.0, p=0.5, scale=[1.0, 1.6])],
                 front=[use("post_rail", every=3.0, p=0.9), use("shrub", every=4.0, p=0.5, y=2.0, scale=[1.0, 1.6])],
                 kerb=[use("road_sign", every=40.0, p=0.3)]),
      lodge("park_woodland", "park_woodland_f", "park_woodland_g", p=0.08, theme="cabins",
            roof=[use("roof_gable", scale_x=True)], front=[use("post_rail", every=3.0)])],
     road="road_patched", slots={"roof": "roof_green", "trim": "wood"}, tint=0.25,
     extra={"park_woodland_og": ("surface", 1, {"kind": "meadow", "colour": [[90, 120, 50]]})})

kind("park_formal", "parkland", "formal garden: gravel, topiary, fountain and railings",
     dict(wall="glass", colour="glass_green", window="grid", cols=4, rows=2, win=[0.9, 0.9], win_top=0.05, sill=False,
          pilasters=10, pilaster_colour="white", string="floor", string_colour="white"),
     dict(wall="ashlar", colour="portland", course=40, block=[80, 140], layout=["arch", "arch", "arch"], pier=0.3),
     ("resin", [185, 175, 150], None),
     [open_block("park_formal_og", p=0.88, theme="formal garden",
                 interior=[use("topiary", every=7.0, p=0.8), use("flower_bed", every=9.0, p=0.5)],
                 centre=[use("fountain")], front=[use("railing", every=3.5), use("gate_piers", every=24.0, p=0.6)],
                 kerb=[use("lamp_victorian", every=16.0)]),
      lodge("park_formal", "park_formal_f", "park_formal_g", p=0.12, theme="orangery", roof=[use("balustrade", repeat=1.2)],
            front=[use("topiary", every=5.0, p=0.6, y=2.0)], kerb=[use("lamp_victorian", every=16.0)])],
     slots={"roof": "roof_slate", "trim": "stone"}, tint=0.15,
     extra={"park_formal_og": ("paving", 1, {"kind": "gravel"})})

kind("park_sports", "parkland", "playing fields with goals, floodlights and mesh fences",
     dict(wall="boards", colour=["white", "sage"], pitch=20, window="square", panes=[1, 1], per_bay=2, frame="green",
          win=[0.6, 0.3], win_top=0.3),
     dict(wall="boards", colour=["white", "sage"], pitch=20, layout=["door_glazed", "window", "window"], window="square",
          panes=[1, 1], g_win=[0.7, 0.3], frame="green", fascia="firm", fascia_px=30, fascia_colour=["green", "navy"]),
     ("resin", [150, 150, 145], None),
     [open_block("park_sports_og", p=0.9, theme="playing field", interior=[use("goal", every=30.0, p=0.8)],
                 front=[use("chain_fence", every=3.0, p=0.95)], kerb=[use("floodlight", every=18.0), use("bin", every=25.0, p=0.4)]),
      lodge("park_sports", "park_sports_f", "park_sports_g", theme="clubhouse", roof=[use("roof_gable", scale_x=True)],
            front=[use("chain_fence", every=3.0)], kerb=[use("floodlight", every=18.0)])],
     slots={"roof": "roof_green", "trim": "wood"}, tint=0.15,
     extra={"park_sports_og": ("surface", 1, {"kind": "pitch", "colour": [[70, 130, 50]]})})

kind("park_cemetery", "parkland", "cemetery: headstones, yews and a flint-and-stone chapel",
     dict(wall="rubble", colour=["grey", [140, 135, 125]], stone=[10, 20], window="gothic", win=[0.28, 0.6], panes=[1, 3],
          frame=[[100, 95, 90]], tracery=True, sill=False),
     dict(wall="rubble", colour=["grey", [140, 135, 125]], stone=[10, 20], layout=["window", "arch", "window"], pointed=True,
          window="gothic", g_win=[0.45, 0.6], panes=[1, 3], frame=[[100, 95, 90]]),
     ("slabs", "dark_grey", [40, 40]),
     [open_block("park_cemetery_og", p=0.88, theme="cemetery",
                 interior=[use("headstone", every=3.5, p=0.8), use("conifer", every=14.0, p=0.4, scale=[0.8, 1.1])],
                 front=[use("garden_wall", every=3.0), use("gate_piers", every=30.0, p=0.5)],
                 kerb=[use("lamp_victorian", every=26.0, p=0.5)]),
      lodge("park_cemetery", "park_cemetery_f", "park_cemetery_g", p=0.12, theme="chapel",
            roof=[use("roof_steep", scale_x=True)], facade_modules=[use("buttress", repeat=3.5, p=0.7)],
            front=[use("headstone", every=3.0, p=0.7, y=2.0)])],
     road="road_tarmac", slots={"roof": "roof_slate", "trim": "stone", "wall": "park_cemetery_w"}, tint=0.15,
     wall=dict(wall="rubble", colour="grey", stone=[10, 20], window="none"),
     extra={"park_cemetery_og": ("surface", 1, {"kind": "meadow", "colour": [[95, 115, 60]]})})

kind("park_allotments", "parkland", "allotments: sheds, fences and beds",
     dict(wall="boards", colour=["green", "timber", "sky"], orient="v", pitch=20, window="square", panes=[2, 1],
          frame="white", win=[0.4, 0.3]),
     dict(wall="boards", colour=["green", "timber", "sky"], orient="v", pitch=20, layout=["door", "window", "door"],
          window="square", panes=[2, 1], g_win=[0.6, 0.35], frame="white", door_surround=None),
     ("resin", "brown", None),
     [open_block("park_allotments_og", p=0.9, theme="allotments",
                 interior=[use("shed", every=7.0, p=0.6), use("flower_bed", every=5.0, p=0.6)],
                 front=[use("post_rail", every=3.0, p=0.7), use("hedge", every=3.0, p=0.4, y=1.0)],
                 kerb=[use("telegraph_pole", every=30.0, p=0.5)]),
      lodge("park_allotments", "park_allotments_f", "park_allotments_g", theme="huts",
            roof=[use("roof_gable", scale_x=True)], front=[use("post_rail", every=3.0)])],
     road="road_patched", slots={"roof": "roof_flat", "trim": "wood"}, tint=0.2,
     extra={"park_allotments_og": ("surface", 1, {"kind": "stripes", "unit": 20, "colour": [[110, 90, 60]]})})

UNSEEN = ["biz_deco", "ter_tudorbeth", "col_modern", "sub_villa", "dock_boatyard", "mkt_slatehung", "park_allotments"]


# parameters of a facade that describe its wall (a kind's plain wall texture keeps these)
WALL_KEYS = ("wall", "colour", "bond", "brick", "joint", "mortar", "bands", "diaper", "diaper_period", "course", "block",
             "rustic", "stone", "lacing", "brick_colour", "finish", "lines", "groove", "tile", "shape", "pitch", "orient",
             "profile", "sheet", "panel", "stagger", "stud", "rails", "braces", "infill")


def _pavement(name, spec):
    """The pavement texture kind of a kind: a ``surface`` of the given kind, colour and unit."""
    surf, colour, unit = spec
    if surf.startswith("surface_"):
        return {"generator": "surface", "count": 1, "params": {"kind": surf[len("surface_"):]}}
    params = {"kind": surf}
    if colour is not None:
        params["colour"] = colour
    if unit is not None:
        params["unit"] = unit
    return {"generator": "surface", "count": 1, "params": params}


def build() -> dict:
    textures = {k: {"generator": g, "count": c, "params": p} for k, (g, c, p) in SHARED.items()}
    styles = {}
    for name, k in KINDS.items():
        textures[name + F] = {"generator": "facade", "count": FACADE_COUNT, "params": k["facade"]}
        textures[name + G] = {"generator": "facade_ground", "count": GROUND_COUNT, "params": k["ground"]}
        textures[name + P] = _pavement(name, k["pavement"])
        wall = k["wall"] or {**{q: v for q, v in k["facade"].items() if q in WALL_KEYS}, "window": "none"}
        textures[name + "_w"] = {"generator": "facade", "count": 1, "params": wall}
        for tk, (g, c, p) in k["extra"].items():
            textures[tk] = {"generator": g, "count": c, "params": p}
        blocks = copy.deepcopy(k["blocks"])
        slots = {"wall": name + "_w", **k["slots"]}
        styles[name] = {"family": k["family"], "label": k["label"], "slots": slots, "tint": k["tint"],
                        "pavement": name + P, "blocks": blocks, "road": k["road"]}
    return {
        "version": 1,
        "about": ("District kinds of the shared repository (world v3): 42 kinds in 7 families, each with its own "
                  "facade, ground-floor and pavement textures (the facade, facade_ground and surface generators), "
                  "building forms and furniture. Schema as assets/styles.json; 'family' names a kind's family, "
                  "'unseen' the kinds that only journeys into new surroundings visit. Written by "
                  "scripts/make_districts.py."),
        "textures": textures,
        "styles": styles,
        "unseen": UNSEEN,
        "repository_weights": {n: 1.0 for n in KINDS},
        "college_weights": {n: 1.0 for n in KINDS if KINDS[n]["family"] in ("college", "parkland")},
        "route_schedule": ["mkt_timber", "ter_victorian", "dock_shed"],
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "assets" / "districts.json"))
    args = ap.parse_args(argv)
    table = build()
    Path(args.out).write_text(json.dumps(table, indent=1) + "\n")
    fam: dict[str, list[str]] = {}
    for n, k in KINDS.items():
        fam.setdefault(k["family"], []).append(n)
    print(f"{args.out}: {len(KINDS)} kinds, {len(table['textures'])} texture kinds; " +
          ", ".join(f"{f} {len(v)}" for f, v in fam.items()))


if __name__ == "__main__":
    main()
