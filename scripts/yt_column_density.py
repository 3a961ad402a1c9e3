"""yt's column density of a gcturb HDF5 snapshot against gcturb's own map (the CSV of
python3 -m analysis.maps --inclination 0 --width 500 --npix 300), for the reader check:
    /usr/bin/python3 scripts/yt_column_density.py SNAPSHOT.hdf5 MAP_i0.csv
Writes yt_cmz.png; prints the mean column density of both and the pixel ratio."""
import sys
import numpy as np
import yt
snap, gcturb_csv = sys.argv[1], sys.argv[2]
ds = yt.load(snap, unit_base={'length': (1.0, 'pc'), 'velocity': (1.0, 'km/s'), 'mass': (1.0, 'Msun')})
p = yt.ProjectionPlot(ds, 'z', ('gas', 'density'), center=ds.arr([0, 0, 0], 'pc'), width=(500, 'pc'),
                      buff_size=(300, 300))
p.set_unit(('gas', 'density'), 'Msun/pc**2')
p.save('yt_cmz.png')
y = p.frb[('gas', 'density')].to('Msun/pc**2').v * 1.98841e33 / (2 * 1.67262192e-24) / 3.085677581491367e18**3
g = np.loadtxt(gcturb_csv, delimiter=',', comments='#')
m = g > 1e3
r = np.log10(y[m] / g[m])
print("mean N: yt %.4g, gcturb %.4g cm^-3 pc; pixels with N > 1e3: median log10(yt/gcturb) %.3f, 16-84%% %.3f..%.3f"
      % (y.mean(), g.mean(), np.median(r), *np.percentile(r, [16, 84])))
