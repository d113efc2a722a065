# How much of a camera-GNSS time offset survives a GNSS-only similarity georegistration, on the Brighton geometry?
import sys, json
import numpy as np
sys.path.insert(0, 'benchmarks'); sys.path.insert(0, '.')
from triangulate_brighton import umeyama
from shoreviz.exterior import read_exterior, enu_from_ecef
from shoreviz.positions import _velocities_from_centres, estimate_time_offset
from shoreviz.frames import geodetic_from_ecef
js = json.load(open('/tmp/positions_b1000/cli.json'))
model = read_exterior('/tmp/positions_b1000/model', 'colmap', 'EPSG:4978').by_name()
names = [p['photo'] for p in js['photos']]
t = np.array([p['time_s'] for p in js['photos']])
c = np.array([model[n].ecef_m for n in names])
o = c.mean(axis=0); lat, lon, _ = geodetic_from_ecef(o.reshape(1, 3)); E = enu_from_ecef(float(np.ravel(lat)[0]), float(np.ravel(lon)[0]))
c_enu = (c - o) @ E.T
v = _velocities_from_centres(t, c_enu, None)
ok = np.all(np.isfinite(v), axis=1)
for dt in (0.2, 0.5):
    g = c_enu.copy(); g[ok] += v[ok] * dt            # GNSS = truth + v dt (photos with a velocity)
    s, r, tr = umeyama(c_enu, g)                     # the GNSS-only georegistration
    d = g - (s * c_enu @ r.T + tr)                   # GNSS - georegistered AT
    to = estimate_time_offset(d[:, :2], v[:, :2])
    print(f"true dt {dt*1000:.0f} ms: after the similarity {to.offset_ms:.0f} ms survives ({to.offset_ms/dt/10:.0f}%); "
          f"rms of v*dt {np.sqrt(np.mean(np.sum((v[ok]*dt)**2, axis=1))):.3f} m, rms left {np.sqrt(np.mean(np.sum(d**2, axis=1))):.3f} m")
