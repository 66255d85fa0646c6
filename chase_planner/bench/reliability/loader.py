# Copyright 2026 chase_planner developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.


"""The loader's cost: load_map and the World build of a large map, in a fresh process."""

import math
import os
from typing import Any, Dict

import numpy as np

__all__ = ['big_map', 'loader_cost']


def big_map(path: str, count: int, seed: int = 0) -> Dict[str, Any]:
    """
    Write a GeoJSON map of ``count`` random 8-gons on a 3 m grid (140,000: about 58 MB).

    :return: its size in MB and polygon count
    """
    import json
    rng = np.random.default_rng([seed, 7])
    side = int(math.ceil(math.sqrt(count)))
    ang = np.sort(rng.uniform(0, 2 * math.pi, (count, 8)), axis=1)
    rad = rng.uniform(0.4, 1.2, (count, 8))
    feats = []
    for k in range(count):
        cx, cy = 3.0 * (k % side), 3.0 * (k // side)
        ring = np.c_[cx + rad[k] * np.cos(ang[k]), cy + rad[k] * np.sin(ang[k])].tolist()
        ring.append(ring[0])
        feats.append({'type': 'Feature', 'properties': {'id': f'p{k}'},
                      'geometry': {'type': 'Polygon', 'coordinates': [ring]}})
    with open(path, 'w', encoding='utf-8') as f:
        json.dump({'type': 'FeatureCollection', 'features': feats}, f)
    return {'mb': os.path.getsize(path) / 1e6, 'polygons': count}


_LOADER = """
import json, resource, sys, time
from chase_planner.io.maps import load_map
from chase_planner.core.world import World
t0 = time.perf_counter(); data = load_map(sys.argv[1]); t1 = time.perf_counter()
world = World(data.polygons(), float(sys.argv[2])); t2 = time.perf_counter()
print(json.dumps({"load_s": t1 - t0, "world_s": t2 - t1, "obstacles": len(world.obstacles),
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def loader_cost(count: int, seed: int = 0, radius: float = 0.0) -> Dict[str, Any]:
    """Measure load_map and the World build of a :func:`big_map` in a fresh process."""
    import json
    import subprocess
    import sys
    import tempfile
    with tempfile.TemporaryDirectory(prefix='chase-reliability-') as tmp:
        path = os.path.join(tmp, 'big.geojson')
        out = big_map(path, count, seed)
        run = subprocess.run([sys.executable, '-c', _LOADER, path, str(radius)],
                             capture_output=True, text=True, timeout=600)
        if run.returncode != 0:
            return dict(out, error=(run.stderr.strip().splitlines() or ['?'])[-1][:300])
        out.update(json.loads(run.stdout))
    return out
