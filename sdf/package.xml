<?xml version="1.0"?>
<package format="2">
  <name>drake_grasp</name>
  <version>0.1.0</version>
  <description>SDFormat robots, objects and textures of drake_grasp; files resolve as package://drake_grasp/...</description>
  <maintainer email="drake-grasp@example.org">drake_grasp developers</maintainer>
  <license>MIT</license>
</package>
