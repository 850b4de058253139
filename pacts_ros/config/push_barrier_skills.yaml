open_barrier: {action: "(open_barrier)", node: open_barrier}
align_t: {action: "(align t)", node: align_t}
align_l: {action: "(align l)", node: align_l}
