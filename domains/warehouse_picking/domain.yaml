# A mobile robot fills one order in a small warehouse: it takes an empty box at the
# dock, picks six items from six shelves, seals the box at the packing table, prints
# a label, labels the box and ships it from the dock.
#
# The demonstrations pick the items in different orders, so the model lets any order
# happen; the preconditions say that heavy items go in first (the kettle after the
# books, the mugs after both) and the vase after the lamp it is wrapped in.  Every
# action has a location and the robot pays the distance it drives: the domain for
# `templan domain best` (the shortest valid tour).  11 actions.
name: warehouse_picking
description: A mobile robot picks six items for one order, packs, labels and ships the box.
initial: []
goal: [box_shipped]
start: dock
actions:
  take_box: {location: dock, cost: 1, adds: [box_ready]}
  pick_books: {location: shelf_1, cost: 2, requires: [box_ready]}
  pick_kettle: {location: shelf_2, cost: 2, requires: [box_ready], after: [pick_books]}
  pick_lamp: {location: shelf_3, cost: 2, requires: [box_ready]}
  pick_mugs: {location: shelf_4, cost: 1, requires: [box_ready], after: [pick_books, pick_kettle]}
  pick_towels: {location: shelf_5, cost: 1, requires: [box_ready]}
  pick_vase: {location: shelf_6, cost: 1, requires: [box_ready], after: [pick_lamp]}
  seal_box: {location: packing, cost: 1, adds: [box_sealed]}
  print_label: {location: printer, cost: 1, adds: [label_printed]}
  attach_label:
    location: packing
    cost: 1
    requires: [box_sealed, label_printed]
    adds: [box_labelled]
  ship_box: {location: dock, cost: 1, requires: [box_labelled], adds: [box_shipped]}
distances:
  dock: {shelf_1: 2.2, shelf_2: 4.1, shelf_3: 6.1, shelf_4: 4.5, shelf_5: 5.7, shelf_6: 7.2, packing: 8.2, printer: 8.0}
  shelf_1: {shelf_2: 2.0, shelf_3: 4.0, shelf_4: 3.0, shelf_5: 3.6, shelf_6: 5.0, packing: 6.1, printer: 6.1}
  shelf_2: {shelf_3: 2.0, shelf_4: 3.6, shelf_5: 3.0, shelf_6: 3.6, packing: 4.1, printer: 4.1}
  shelf_3: {shelf_4: 5.0, shelf_5: 3.6, shelf_6: 3.0, packing: 2.2, printer: 2.2}
  shelf_4: {shelf_5: 2.0, shelf_6: 4.0, packing: 6.3, printer: 7.2}
  shelf_5: {shelf_6: 2.0, packing: 4.5, printer: 5.7}
  shelf_6: {packing: 2.8, printer: 4.5}
  packing: {printer: 2.0}
demonstrations:
  - [take_box, pick_books, pick_kettle, pick_mugs, pick_lamp, pick_vase, pick_towels,
     seal_box, print_label, attach_label, ship_box]
  - [take_box, pick_lamp, pick_books, pick_vase, pick_kettle, pick_towels, pick_mugs,
     print_label, seal_box, attach_label, ship_box]
  - [take_box, pick_towels, pick_lamp, pick_books, pick_vase, pick_kettle, pick_mugs,
     seal_box, print_label, attach_label, ship_box]
