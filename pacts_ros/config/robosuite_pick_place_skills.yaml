# skill -> the ground PDDL action it achieves, the node that runs it, and its order where a
# plan may take the objects in any order: tallest first, as the expert does, because the
# fingers closing on a short object can topple a tall neighbour still standing beside it
# (offline chains on 60 scenes: 58 with this order, 52 in the goal's order).
pick_place_cereal: {action: "(pick_place cereal)", node: pick_place_cereal, order: 0}
pick_place_milk: {action: "(pick_place milk)", node: pick_place_milk, order: 1}
pick_place_can: {action: "(pick_place can)", node: pick_place_can, order: 2}
pick_place_bread: {action: "(pick_place bread)", node: pick_place_bread, order: 3}
