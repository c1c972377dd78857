# The paper's sec. 6.1 workflow as a Makefile: a velocity cube -> gm-extract (strata by velocity
# ranges, features thinner than 2 cells removed, contacts separated, dip/azimuth smoothing) ->
# gm-remesh (curvature sizing between two spacings) -> gm-tet (one region per stratum).
#
# The cube is generated (bench/extract_gen.py: five layers dipping 8 degrees, a normal fault,
# small lenses; cells 25 x 25 x 10 m). `make demo` runs it at 60 x 40 x 40 cells; the paper's
# size is NX=500 NY=500 NZ=1000 with SPACING_MIN=100 SPACING_MAX=500 (a bench-sized run).
#   make -C examples/extract BIN=../../build/bin OUT=/tmp/sec61 NX=200 NY=150 NZ=100
# Then the paper's three inserted planes (Fig. 9-10): gm-intersect cuts them into the extracted
# model inside the cube, gm-remesh makes it uniform, gm-tet fills every region.
BIN ?= ../../build/bin
OUT ?= ../../build/demo/extract
PYTHON ?= /usr/bin/python3
NX ?= 60
NY ?= 40
NZ ?= 40
RANGES ?= 1400,1920,2470,3120,3870,4600
SPACING_MIN ?= 50
SPACING_MAX ?= 150
TOLERANCE ?= 5

PLANE_SPACING ?= 80

VIEW = $(BIN)/gm-view
PICTURES := $(OUT)/extracted.png $(OUT)/remeshed.png $(OUT)/tet_cut.png $(OUT)/with_planes.png

all: $(OUT)/tet.vtu $(OUT)/tet.inp $(OUT)/remeshed_quality.json $(OUT)/planes_tet.vtu $(PICTURES)

# Pictures of the stages (gm-view): extracted strata, remeshed (coloured by edge length: the
# curvature sizing), the tets cut through the middle, and the model with the three planes.
$(OUT)/extracted.png: $(OUT)/extracted.inp
	$(VIEW) $< --color region -o $@ -q
$(OUT)/remeshed.png: $(OUT)/remeshed.inp
	$(VIEW) $< --color spacing --edges -o $@ -q
$(OUT)/tet_cut.png: $(OUT)/tet.inp
	$(VIEW) $< --cut Y=50% -o $@ -q
$(OUT)/with_planes.png: $(OUT)/with_planes.inp
	$(VIEW) $< --color region -o $@ -q

$(OUT)/cube/cube.json: ../../bench/extract_gen.py
	mkdir -p $(OUT)
	$(PYTHON) $< $(OUT)/cube --nx $(NX) --ny $(NY) --nz $(NZ) --lenses 6 > /dev/null 2>&1

# Stair case: strata by velocity, features under 2 cells in any direction removed, contacts
# discarded, 20 iterations of dip/azimuth smoothing (dip estimated from the stair case).
$(OUT)/extracted.inp: $(OUT)/cube/cube.json
	$(BIN)/gm-extract $< --ranges $(RANGES) --min-thickness 2,2,2 --smooth-iterations 20 \
	  -o $@ --report $(OUT)/extract.json -q

# Curvature-controlled remeshing between the two spacings.
$(OUT)/remeshed.inp: $(OUT)/extracted.inp
	$(BIN)/gm-remesh $< --spacing $(SPACING_MAX) --curvature-tolerance $(TOLERANCE) \
	  --min-spacing $(SPACING_MIN) --max-spacing $(SPACING_MAX) -o $@ --report $(OUT)/remesh.json -q
$(OUT)/remeshed_quality.json: $(OUT)/remeshed.inp
	$(BIN)/gm-quality $< --spacing $(SPACING_MAX) -q > $@

# Tetrahedra, one region per stratum.
$(OUT)/tet.inp $(OUT)/tet.vtu: $(OUT)/remeshed.inp
	$(BIN)/gm-tet $< -o $@ --report $(OUT)/tet.json -q

# The three planes, placed from the cube's extent; cut into the model, remeshed, filled.
PLANES := $(OUT)/planes_across.obj $(OUT)/planes_deep.obj $(OUT)/planes_corner.obj
$(PLANES) $(OUT)/planes_box.txt: $(OUT)/cube/cube.json planes.py
	$(PYTHON) planes.py $< $(OUT)/planes --step $(PLANE_SPACING)
$(OUT)/with_planes.inp: $(OUT)/extracted.inp $(PLANES) $(OUT)/planes_box.txt
	$(BIN)/gm-intersect $(OUT)/extracted.inp $(PLANES) --box $$(cat $(OUT)/planes_box.txt) \
	  --spacing $(PLANE_SPACING) -o $@ \
	  --report $(OUT)/with_planes_intersect.json -q
$(OUT)/with_planes_remeshed.inp: $(OUT)/with_planes.inp
	$(BIN)/gm-remesh $< --spacing $(PLANE_SPACING) -o $@ --report $(OUT)/with_planes_remesh.json -q
$(OUT)/planes_tet.vtu: $(OUT)/with_planes_remeshed.inp
	$(BIN)/gm-tet $< -o $@ --report $(OUT)/planes_tet.json -q

.PHONY: all
