"""Random batches in the form DUET's REVERIE agent (reverie/agent_obj.py)
gives its model: padded, batch-first, with DUET's masks and viewpoint id
lists, for the parity script and the bench."""
import torch


def _lens_mask(lens, max_len=None):
    lens = torch.as_tensor(lens)
    max_len = int(lens.max()) if max_len is None else max_len
    return torch.arange(max_len).unsqueeze(0) < lens.unsqueeze(1)


def text_batch(config, lens, g):
    """_language_variable: token ids (0 = padding) and their mask."""
    mask = _lens_mask(lens)
    ids = torch.randint(1, config["vocab_size"], mask.shape, generator=g) * mask
    return {"txt_ids": ids.long(), "txt_masks": mask}


def panorama_batch(config, views, obj_lens, n_cands, g):
    """_panorama_feature_variable: `views` views per viewpoint (the first n_cands[i] are
    candidates), obj_lens[i] objects, or obj_lens None for no object features at all."""
    B = len(n_cands)
    view_fts = torch.randn(B, views, config["image_feat_size"], generator=g)
    objs = [0] * B if obj_lens is None else obj_lens
    L = views + max(objs)
    loc = torch.randn(B, L, config["angle_feat_size"] + 3, generator=g) * _lens_mask([views + o for o in objs], L)[..., None]
    nav_types = torch.zeros(B, L, dtype=torch.long)
    for i in range(B):
        nav_types[i, :n_cands[i]] = 1
        nav_types[i, views:views + objs[i]] = 2
    batch = {"view_img_fts": view_fts, "loc_fts": loc, "nav_types": nav_types,
             "view_lens": torch.full((B,), views, dtype=torch.long), "obj_lens": torch.tensor(objs, dtype=torch.long)}
    if obj_lens is None:
        batch["obj_img_fts"] = None
    else:
        O = max(objs)
        batch["obj_img_fts"] = torch.randn(B, O, config["obj_feat_size"], generator=g) * _lens_mask(objs, O)[..., None]
    return batch


def _episode_graph(i, n_visited, n_more, n_cands, g):
    """Node ids of episode i: visited nodes, candidates (the first one leads back to
    a visited node when there is one besides the current), and n_more unvisited
    nodes seen earlier that are not candidates here (reached by backtracking)."""
    visited = [f"vp{i}_{k}" for k in range(n_visited)]
    back = n_visited >= 2 and n_cands >= 2
    fresh = [f"vp{i}_{100 + k}" for k in range(n_cands - back)]
    cands = ([visited[-2]] if back else []) + fresh
    unvisited = fresh + [f"vp{i}_{200 + k}" for k in range(n_more)]
    unvisited = [unvisited[j] for j in torch.randperm(len(unvisited), generator=g).tolist()]
    return visited, unvisited, cands


def navigation_batch(spec, txt_embeds, txt_masks, pano_embeds, pano, g):
    """_nav_gmap_variable + _nav_vp_variable; spec[i] = (visited nodes, unvisited non-candidates)."""
    B, H = pano_embeds.size(0), pano_embeds.size(2)
    n_cands = (pano["nav_types"] == 1).sum(1).tolist()
    graphs = [_episode_graph(i, spec[i][0], spec[i][1], n_cands[i], g) for i in range(B)]
    gmap_vpids = [[None] + v + u for v, u, _ in graphs]
    lens = [len(x) for x in gmap_vpids]
    G = max(lens)
    gmap_masks = _lens_mask(lens)
    img = torch.randn(B, G, H, generator=g) * gmap_masks[..., None]
    img[:, 0] = 0  # the stop token's
    step_ids = torch.zeros(B, G, dtype=torch.long)
    visited_masks = torch.zeros(B, G, dtype=torch.bool)
    dists = torch.zeros(B, G, G)
    for i, (v, u, _) in enumerate(graphs):
        step_ids[i, 1:1 + len(v)] = torch.arange(1, 1 + len(v))
        visited_masks[i, 1:1 + len(v)] = True
        n = lens[i]
        d = torch.rand(n - 1, n - 1, generator=g) * 9 + 1
        d = torch.triu(d, 1)
        dists[i, 1:n, 1:n] = d + d.t()
    pos = torch.randn(B, G, 7, generator=g) * gmap_masks[..., None]
    L = pano_embeds.size(1)
    vp_lens = pano["view_lens"] + pano["obj_lens"] + 1
    vp_pos = torch.randn(B, L + 1, 14, generator=g) * _lens_mask(vp_lens, L + 1)[..., None]
    batch = {
        "txt_embeds": txt_embeds, "txt_masks": txt_masks,
        "gmap_img_embeds": img, "gmap_step_ids": step_ids, "gmap_pos_fts": pos, "gmap_masks": gmap_masks,
        "gmap_pair_dists": dists, "gmap_visited_masks": visited_masks, "gmap_vpids": gmap_vpids,
        "vp_img_embeds": torch.cat([torch.zeros_like(pano_embeds[:, :1]), pano_embeds], 1),
        "vp_pos_fts": vp_pos, "vp_masks": _lens_mask(vp_lens),
        "vp_nav_masks": torch.cat([torch.ones(B, 1, dtype=torch.bool), pano["nav_types"] == 1], 1),
        "vp_obj_masks": (torch.cat([torch.zeros(B, 1, dtype=torch.bool), pano["nav_types"] == 2], 1)
                         if pano["obj_img_fts"] is not None else None),
        "vp_cand_vpids": [[None] + c for _, _, c in graphs],
    }
    return batch


def vpid_tensor(lists):
    """Viewpoint id lists as mic-duet-forward reads them: 'vp<i>_<k>' -> i * 1000 + k, None -> -1, -2 after the end."""
    width = max(len(x) for x in lists)
    out = torch.full((len(lists), width), -2, dtype=torch.long)
    for i, ids in enumerate(lists):
        for j, vp in enumerate(ids):
            if vp is None:
                out[i, j] = -1
            else:
                a, b = vp[2:].split("_")
                out[i, j] = int(a) * 1000 + int(b)
    return out
