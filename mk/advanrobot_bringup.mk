# Targets of advanrobot_bringup (issue 10): robot model, launch files, rviz config.
.PHONY: test-bringup urdf

test-bringup: $(STAMP) ## advanrobot_bringup: URDF vs robot.yaml, launch files, rviz config, robot.launch sim:=true tf
	@$(RUN) python -m pytest src/advanrobot_bringup -q

urdf: $(STAMP) ## expand the reference robot's xacro to out/urdf/advanrobot.urdf
	@mkdir -p out/urdf && $(RUN) xacro src/advanrobot_bringup/urdf/advanrobot.urdf.xacro -o out/urdf/advanrobot.urdf
	@echo "out/urdf/advanrobot.urdf"
