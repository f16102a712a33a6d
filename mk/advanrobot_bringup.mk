# Targets of advanrobot_bringup (issue 10): robot model, launch files, rviz config.
.PHONY: test-bringup urdf bench-demo

test-bringup: $(STAMP) ## advanrobot_bringup: URDF vs robot.yaml, launch files, rviz config, robot.launch sim:=true tf
	@$(RUN) python -m pytest src/advanrobot_bringup -q

urdf: $(STAMP) ## expand the reference robot's xacro to out/urdf/advanrobot.urdf
	@mkdir -p out/urdf && $(RUN) xacro src/advanrobot_bringup/urdf/advanrobot.urdf.xacro -o out/urdf/advanrobot.urdf
	@echo "out/urdf/advanrobot.urdf"

bench-demo: $(STAMP) ## make demo on demo_store, its summary also to out/bench/demo.json (make demo itself writes only out/demo)
	@$(RUN) bash tools/demo.sh --bench-json out/bench/demo.json
