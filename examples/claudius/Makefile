# The paper's sec. 6.3 workflow (gap closure) on Claudius: four horizons picked on seismic, as
# point sets, and an interpreted fault that stops inside the box (shared/data/implicit-benchmark,
# read in place, never copied). The picks stop short of the fault and of the box; the chain
# closes every gap and meshes the five layers:
#   gm-triangulate  one surface per horizon (Strati column), never bridging the fault
#   gm-extend       open borders within 400 m of the fault or the box extended to it (+ half an
#                   edge past it), along the border strip's dip
#   gm-intersect    one conforming model in the box; extensions past the curves trimmed; where
#                   horizon C, bridged over a gap in its picks, dips below D, C ends on D
#   gm-remesh       100 m triangles
#   gm-tet          tetrahedra, one region per layer
#   make -C examples/claudius BIN=../../build/bin OUT=/tmp/claudius
BIN ?= ../../build/bin
OUT ?= ../../build/demo/claudius
DATA ?= ../../../shared/data/implicit-benchmark/Claudius
BOX ?= 548800,7816600,-11010,552500,7822000,-8400
TOLERANCE ?= 400
SPACING ?= 100

VIEW = $(BIN)/gm-view
PICTURES := $(OUT)/triangulated.png $(OUT)/extended.png $(OUT)/intersected.png \
            $(OUT)/remeshed.png $(OUT)/tet_cut.png

all: $(OUT)/tet.vtu $(OUT)/tet.inp $(OUT)/remeshed_quality.json $(PICTURES)

# Pictures of the stages (gm-view): the horizons triangulated from the picks with the fault, the
# extensions (their own patches), the intersected model by region, remeshed, tets cut.
$(OUT)/triangulated.png: $(OUT)/horizons.obj
	$(VIEW) $< $(DATA)/Fault.ts -o $@ -q
$(OUT)/extended.png: $(OUT)/extended.obj
	$(VIEW) $< --color patch -o $@ -q
$(OUT)/intersected.png: $(OUT)/model.obj
	$(VIEW) $< --color region -o $@ -q
$(OUT)/remeshed.png: $(OUT)/remeshed.inp
	$(VIEW) $< --edges -o $@ -q
$(OUT)/tet_cut.png: $(OUT)/tet.inp
	$(VIEW) $< --cut X=50% -o $@ -q

$(OUT)/horizons.obj: $(DATA)/APoints.csv $(DATA)/BPoints.csv $(DATA)/CPoints.csv $(DATA)/DPoints.csv
	mkdir -p $(OUT)
	$(BIN)/gm-triangulate $^ --faults $(DATA)/Fault.ts --max-edge 8000 -o $@ \
	  --report $(OUT)/triangulate.json -q

$(OUT)/extended.obj: $(OUT)/horizons.obj
	$(BIN)/gm-extend $< $(DATA)/Fault.ts --tolerance $(TOLERANCE) --overshoot 0.5 --box $(BOX) \
	  -o $@ --report $(OUT)/extend.json -q

$(OUT)/model.obj: $(OUT)/extended.obj
	$(BIN)/gm-intersect $< --box $(BOX) --spacing $(SPACING) --trim $(TOLERANCE) -o $@ \
	  --report $(OUT)/intersect.json -q

$(OUT)/remeshed.inp: $(OUT)/model.obj
	$(BIN)/gm-remesh $< --spacing $(SPACING) -o $@ --report $(OUT)/remesh.json -q
$(OUT)/remeshed_quality.json: $(OUT)/remeshed.inp
	$(BIN)/gm-quality $< --spacing $(SPACING) -q > $@

$(OUT)/tet.inp $(OUT)/tet.vtu: $(OUT)/remeshed.inp
	$(BIN)/gm-tet $< -o $@ --report $(OUT)/tet.json -q

.PHONY: all
