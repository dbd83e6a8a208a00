import array, math, random, sys
# noframe.py OUT.nrrd SEED BLOBS: a CT-like volume (112 x 112 x 40, 0.7 x 0.7 x 1.5 mm) with no frame.
# A CT-like volume with no frame: a soft-tissue body, noise, and bright round blobs the size of
# a fiducial's section spread through it (calcification-like, 2-4 slices each).
random.seed(int(sys.argv[2]))
nx, ny, nz, sx, sz = 112, 112, 40, 0.7, 1.5
blobs = [(random.uniform(-30, 30), random.uniform(-30, 30), random.uniform(0, nz * sz), random.uniform(1.5, 2.5)) for _ in range(int(sys.argv[3]))]
data = array.array("h")
for k in range(nz):
    z = k * sz
    near = [b for b in blobs if abs(b[2] - z) < b[3]]
    for j in range(ny):
        y = (j - ny / 2) * sx
        for i in range(nx):
            x = (i - nx / 2) * sx
            v = 40.0 if x * x / 1600 + y * y / 1225 < 1 else -1000.0
            for bx, by, bz, r in near:
                rr = r * r - (bz - z) ** 2
                if (x - bx) ** 2 + (y - by) ** 2 < rr:
                    v = 900.0
            data.append(int(v + random.gauss(0, 15)))
with open(sys.argv[1], "wb") as f:
    f.write(("NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: %d %d %d\n"
             "space directions: (%g,0,0) (0,%g,0) (0,0,%g)\nendian: little\nencoding: raw\nspace origin: (%g,%g,0)\n\n"
             % (nx, ny, nz, sx, sx, sz, -nx / 2 * sx, -ny / 2 * sx)).encode())
    f.write(data.tobytes())
