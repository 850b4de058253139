# skill -> the ground PDDL action it achieves and the node that runs it
pack_red: {action: "(pack red)", node: pack_red}
pack_green: {action: "(pack green)", node: pack_green}
pack_blue: {action: "(pack blue)", node: pack_blue}
pack_yellow: {action: "(pack yellow)", node: pack_yellow}
