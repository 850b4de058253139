# skill -> the ground PDDL action it achieves and the node that runs it
pick_place_milk: {action: "(pick_place milk)", node: pick_place_milk}
pick_place_bread: {action: "(pick_place bread)", node: pick_place_bread}
pick_place_cereal: {action: "(pick_place cereal)", node: pick_place_cereal}
pick_place_can: {action: "(pick_place can)", node: pick_place_can}
