open_barrier: {action: "(open_barrier)", node: open_barrier}
push_through_t: {action: "(push_through t)", node: push_through_t}
push_through_l: {action: "(push_through l)", node: push_through_l}
align_t: {action: "(align t)", node: align_t}
align_l: {action: "(align l)", node: align_l}
