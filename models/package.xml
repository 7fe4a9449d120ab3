<?xml version="1.0"?>
<!-- Lets model files and model directives say package://drake_brake_models/... -->
<package format="2">
  <name>drake_brake_models</name>
  <version>0.1.0</version>
  <description>Robot and scene models of drake_brake.</description>
  <maintainer email="drake-brake@example.invalid">drake_brake developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
