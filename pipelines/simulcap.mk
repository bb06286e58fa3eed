# SimulCap per-sequence pipeline. Targets are the stage artifacts, so make re-runs only
# what is stale (an artifact is its folder's stage.json, written last by every stage).
#
#   make -f pipelines/simulcap.mk SEQ=sequences/testscene RUN=runs/testscene
#   make -f pipelines/simulcap.mk SEQ=sequences/synth-default all capture
#   make -f pipelines/simulcap.mk SEQ=... RUN=... CONFIG="configs/ablation/x.jsonc" SET="a.b=1"
#
# Variables
#   SEQ      input RGBD sequence folder (datasets/README.md)                  [required]
#   RUN      run folder; each stage writes RUN/<stage>/                       [runs/<SEQ name>]
#   BIN      folder of the simulcap-* executables                            [build/bin]
#   CONFIG   config overlays, applied in order                               []
#   SET      key=value overrides                                             []
#   THREADS  worker threads per stage (0 = all cores)                        [0]
#   SEED     random seed                                                     [0]
# Swapping a stage (ablations, baselines): every stage's command is a variable, e.g.
#   make -f pipelines/simulcap.mk ... INSPECT=/path/to/my-inspect
# A replacement must accept the same arguments and write the same artifact.
#
# Stages so far: inspect (validation report + contact sheet), for synthetic sequences a
# preview of the ground-truth canonical avatar, parse (garment labels), track-body (first
# form), fuse (part 1: the canonical volumes from track-body's poses) and mesh (Poisson and
# remeshing). Each later stage adds a rule
# of the same shape: RUN/<stage>/stage.json depends on the previous artifacts, the stage's
# executable and RUN/.flags.

ifndef SEQ
$(error SEQ is required: make -f pipelines/simulcap.mk SEQ=path/to/sequence [RUN=runs/name])
endif
SEQ     := $(patsubst %/,%,$(SEQ))
RUN     ?= runs/$(notdir $(SEQ))
BIN     ?= build/bin
CONFIG  ?=
SET     ?=
THREADS ?= 0
SEED    ?= 0

INSPECT ?= $(BIN)/simulcap-inspect
PREVIEW ?= $(BIN)/simulcap-preview
# track-body: the articulated body through the sequence (a swap takes the same arguments,
# e.g. the ground-truth oracle once it exists); TRACK_BODY_ARGS adds options
# (--body FILE.body, --frames performance).
TRACK_BODY ?= $(BIN)/simulcap-track-body
TRACK_BODY_ARGS ?=
#   e.g. TRACK_BODY="$(BIN)/simulcap-oracle track-body": the true poses (ablation)
# parse: garment labels for every frame (a swap takes the same arguments, e.g.
# PARSE="$(BIN)/simulcap-oracle parse": the ground-truth labels); PARSE_ARGS adds options
# (--floor FILE, --body FILE.body).
PARSE ?= $(BIN)/simulcap-parse
PARSE_ARGS ?=
# fuse (part 1): the canonical TSDF and parsing volume from the poses of RUN/track-body
# (FUSE_INPUTS) and parse's labels. The swap FUSE="$(BIN)/simulcap-oracle fuse" FUSE_INPUTS=
# fuses with the true poses, body and floor from gt/ (the ablation "fusion with true
# poses"; TRACK_BODY="$(BIN)/simulcap-oracle track-body" gives the same volumes).
FUSE ?= $(BIN)/simulcap-fuse
FUSE_INPUTS ?= --floor $(RUN)/track-body/floor.json --poses $(RUN)/track-body/poses.json \
               --body $(RUN)/track-body/body.body
FUSE_ARGS ?=
# mesh: the fused surface closed (Poisson) and remeshed to 2 cm (a swap takes the same
# arguments, e.g. MESH="$(BIN)/simulcap-oracle mesh $(SEQ)": gt/canonical/outer.ply, the
# true envelope, as dressed.ply).
MESH ?= $(BIN)/simulcap-mesh
MESH_ARGS ?=
EVAL ?= $(BIN)/simulcap-eval

COMMON := $(foreach c,$(CONFIG),--config $(c)) $(foreach s,$(SET),--set $(s)) \
          --threads $(THREADS) --seed $(SEED)

# The frames of the sequence: a changed or added frame makes every stage stale.
SEQ_FILES := $(SEQ)/camera.json $(wildcard $(SEQ)/sequence.json $(SEQ)/timestamps.txt \
             $(SEQ)/depth/*.png $(SEQ)/color/*.png)

.PHONY: all inspect canonical capture parse track-body fuse mesh evaluate clean
.DELETE_ON_ERROR:

# canonical: a picture of the ground-truth canonical avatar (synthetic sequences only).
CANONICAL := $(wildcard $(SEQ)/gt/canonical/all.ply)
all: inspect $(if $(CANONICAL),canonical)

# capture: the capture stages, for a sequence of a person (a turn-around, then a
# performance); `all` stays the checks and previews any sequence has.
capture: parse track-body fuse mesh

# evaluate: every capture artifact against the ground truth (synthetic sequences), into
# RUN/eval/<stage>/report.json.
evaluate: $(RUN)/eval/parse/stage.json $(RUN)/eval/track-body/stage.json \
          $(if $(wildcard $(SEQ)/gt/canonical/outer.ply),$(RUN)/eval/fuse/stage.json $(RUN)/eval/mesh/stage.json)

$(RUN)/eval/mesh/stage.json: $(RUN)/mesh/stage.json $(firstword $(EVAL))
	$(EVAL) mesh $(RUN) $(SEQ) --output $(RUN)/eval/mesh $(COMMON)

$(RUN)/eval/fuse/stage.json: $(RUN)/fuse/stage.json $(firstword $(EVAL))
	$(EVAL) fuse $(RUN) $(SEQ) --output $(RUN)/eval/fuse $(COMMON)

$(RUN)/eval/parse/stage.json: $(RUN)/parse/stage.json $(firstword $(EVAL))
	$(EVAL) parse $(RUN) $(SEQ) --output $(RUN)/eval/parse $(COMMON)

$(RUN)/eval/track-body/stage.json: $(RUN)/track-body/stage.json $(firstword $(EVAL))
	$(EVAL) track-body $(RUN) $(SEQ) --output $(RUN)/eval/track-body $(COMMON)

# RUN/.flags changes only when the command-line flags change, so a different --set or
# --seed re-runs the stages, while an unchanged one does not.
$(RUN)/.flags: FORCE | $(RUN)
	@echo '$(COMMON) $(CONFIG)' | cmp -s - $@ || echo '$(COMMON) $(CONFIG)' > $@
FORCE:

$(RUN):
	mkdir -p $@

inspect: $(RUN)/inspect/summary.txt

# simulcap-inspect is a checker rather than a stage: it writes no folder of its own, so the
# rule gives it one (summary + contact sheet), written to temporaries and renamed.
$(RUN)/inspect/summary.txt: $(SEQ_FILES) $(CONFIG) $(RUN)/.flags
	mkdir -p $(RUN)/inspect
	$(INSPECT) $(SEQ) --sheet $(RUN)/inspect/sheet.png $(COMMON) > $@.tmp
	mv $@.tmp $@

canonical: $(RUN)/canonical/dressed.png

$(RUN)/canonical/dressed.png: $(CANONICAL) $(RUN)/.flags
	mkdir -p $(RUN)/canonical
	$(PREVIEW) $(CANONICAL) --png $@ --views 4 $(COMMON)

parse: $(RUN)/parse/stage.json

$(RUN)/parse/stage.json: $(SEQ_FILES) $(CONFIG) $(RUN)/.flags $(firstword $(PARSE))
	$(PARSE) $(SEQ) --output $(RUN)/parse $(PARSE_ARGS) $(COMMON)

track-body: $(RUN)/track-body/stage.json

$(RUN)/track-body/stage.json: $(SEQ_FILES) $(CONFIG) $(RUN)/.flags $(firstword $(TRACK_BODY))
	$(TRACK_BODY) $(SEQ) --output $(RUN)/track-body $(TRACK_BODY_ARGS) $(COMMON)

fuse: $(RUN)/fuse/stage.json

# (track-body is a prerequisite only while FUSE_INPUTS names its files.)
$(RUN)/fuse/stage.json: $(RUN)/parse/stage.json $(if $(strip $(FUSE_INPUTS)),$(RUN)/track-body/stage.json) \
                        $(RUN)/.flags $(firstword $(FUSE))
	$(FUSE) $(SEQ) --parse $(RUN)/parse $(FUSE_INPUTS) --output $(RUN)/fuse $(FUSE_ARGS) $(COMMON)

mesh: $(RUN)/mesh/stage.json

$(RUN)/mesh/stage.json: $(RUN)/fuse/stage.json $(RUN)/.flags $(firstword $(MESH))
	$(MESH) --fuse $(RUN)/fuse --output $(RUN)/mesh $(MESH_ARGS) $(COMMON)

clean:
	rm -rf $(RUN)
