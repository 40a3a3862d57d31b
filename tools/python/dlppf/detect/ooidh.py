"""OoIDH (Le et al., Section 3.3): one top view's detections sorted and grouped by class id, the instances
per class counted, and the pose query list. The same total order as the C++ BuildQueryList
(src/detect/ooidh.cc): class id, score descending, then the box [x, y, w, h]; so the list does not depend
on the order the network emitted its detections in."""


def build_query_list(detections, allowed=None):
    """detections: dicts with category_id, score, bbox. Returns (count per class, queries); a query is a dict
    with query_id, obj_id, instance, score, bbox, u, v (the box centre) and diameter_px (its diagonal)."""
    ds = [d for d in detections if not allowed or d["category_id"] in allowed]
    ds.sort(key=lambda d: (d["category_id"], -d["score"], *d["bbox"]))
    counts, queries = {}, []
    for d in ds:
        c = d["category_id"]
        x, y, w, h = d["bbox"]
        queries.append({"query_id": len(queries), "obj_id": c, "instance": counts.get(c, 0), "score": d["score"],
                        "bbox": list(d["bbox"]), "u": x + 0.5 * w, "v": y + 0.5 * h, "diameter_px": (w * w + h * h) ** 0.5})
        counts[c] = counts.get(c, 0) + 1
    return counts, queries
