;; Two balls, mixed-case names and a comment inside the init list.
(define (problem Gripper-2)
  (:domain gripper-strips)
  (:objects RoomA RoomB Ball1 Ball2 Left Right)
  (:init (room RoomA) (room RoomB) (ball Ball1) (ball Ball2)
         ; both grippers start empty
         (gripper Left) (gripper Right) (free Left) (free Right)
         (at-robby RoomA) (at Ball1 RoomA) (at Ball2 RoomA))
  (:goal (and (at Ball1 RoomB) (at Ball2 RoomB))))
