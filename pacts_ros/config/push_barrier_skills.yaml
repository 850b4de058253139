# `order`: where a plan's steps may run in either order, one block is taken through and aligned
# before the other goes through, as the whole-scene demonstrations do: a block left just past
# the gap lies in the other's way, a state no transit demonstration shows.
open_barrier: {action: "(open_barrier)", node: open_barrier}
push_through_t: {action: "(push_through t)", node: push_through_t, order: 0}
align_t: {action: "(align t)", node: align_t, order: 1}
push_through_l: {action: "(push_through l)", node: push_through_l, order: 2}
align_l: {action: "(align l)", node: align_l, order: 3}
