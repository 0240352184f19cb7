"""Joints from members: beams and boards that meet, designed as one part per member (core.joints.members)."""

from core.joints.members import Joint, Member, MemberError, check_tool_fits, joint_from_members

__all__ = ["Joint", "Member", "MemberError", "check_tool_fits", "joint_from_members"]
