"""The product construction as it was before the lean-memory rewrite: every
array int64, the complete product's (entry, automaton state) edge list in memory at once and one
``scipy.sparse.csgraph.breadth_first_order``. Kept as the oracle of the numbering, values and marks
that ``verify.problem.product.build_product`` must reproduce exactly."""

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order
from secplan.models.game import SILENT


def reference_arrays(game, dra, initial=None):
    """The old ``build_product``'s arrays (all int64, probability float64) as a dict."""
    S, Q = game.num_states, dra.num_states
    dst_tab, mark_tab = dra.tabulate(game.letters)
    E = game.num_entries
    letter = game.letter.astype(np.int64)
    silent = letter == SILENT
    lsafe = np.where(silent, 0, letter)
    qs = np.arange(Q, dtype=np.int64)
    if dst_tab.shape[1] == 0:
        dst_q = np.broadcast_to(qs, (E, Q)).copy()
        mark_q = np.zeros((E, Q), dtype=np.int64)
    else:
        dst_q = np.where(silent[:, None], qs[None, :], dst_tab.T[lsafe])
        mark_q = np.where(silent[:, None], 0, mark_tab.T[lsafe])
    src_state = game.choice_state[game.entry_choice]
    src_node = (src_state[:, None] * Q + qs[None, :]).ravel()
    dst_node = (game.successor[:, None] * Q + dst_q).ravel()
    init_states = game.initial if initial is None else np.atleast_1d(np.asarray(initial, dtype=np.int64))
    root = init_states * Q + dra.initial
    roots = np.unique(root)
    rows = np.concatenate([src_node + 1, np.zeros(roots.size, dtype=np.int64)])
    cols = np.concatenate([dst_node + 1, roots + 1])
    graph = csr_matrix((np.ones(rows.size, dtype=np.float32), (rows, cols)), shape=(S * Q + 1, S * Q + 1))
    order = breadth_first_order(graph, 0, directed=True, return_predecessors=False)[1:] - 1
    order = order.astype(np.int64)
    N = order.size
    table = np.full(S * Q, -1, dtype=np.int64)
    table[order] = np.arange(N, dtype=np.int64)
    gs, qa = order // Q, order % Q
    nrows = np.diff(game.row_start)[gs]
    row_start = np.concatenate([[0], np.cumsum(nrows)]).astype(np.int64)
    first = game.row_start[gs]
    base_row = (np.repeat(first - row_start[:-1], nrows) + np.arange(int(row_start[-1]))).astype(np.int64)
    row_q = np.repeat(qa, nrows)
    nent = np.diff(game.entry_start)[base_row]
    entry_start = np.concatenate([[0], np.cumsum(nent)]).astype(np.int64)
    efirst = game.entry_start[base_row]
    base_entry = (np.repeat(efirst - entry_start[:-1], nent) + np.arange(int(entry_start[-1]))).astype(np.int64)
    entry_q = np.repeat(row_q, nent)
    successor = table[game.successor[base_entry] * Q + dst_q[base_entry, entry_q]]
    return {
        "owner": game.owner[gs].astype(np.int8),
        "row_start": row_start,
        "entry_start": entry_start,
        "successor": successor,
        "probability": game.probability[base_entry].astype(np.float64),
        "marks": mark_q[base_entry, entry_q].astype(np.int64),
        "base_row": base_row,
        "base_entry": base_entry,
        "initial": table[root],
        "game_state": gs,
        "aut_state": qa,
        "table": table.reshape(S, Q),
    }
