; The office domain as the paper writes it: motion costs come from a semantic
; attachment through (triggered ?from ?to) and the indirect fluent (external).
; Unlike the paper, a move to the region the robot is in is excluded: with a
; history-dependent attachment such a zero-length move would still change the
; attachment state, giving endless zero-cost successors.
(define (domain office-attachment)
  (:requirements :typing :durative-actions :numeric-fluents :equality :negative-preconditions)
  (:types robot region)
  (:predicates (robot_in ?v - robot ?r - region)
               (collected ?r - region)
               (reached ?r - region)
               (cubicle ?r - region)
               (lift ?r - region))
  (:functions (act-cost) (goal-trace) (external) (bound)
              (triggered ?from ?to - region) (get ?r - region))
  (:durative-action goto_region
    :parameters (?v - robot ?from ?to - region)
    :duration (= ?duration 100)
    :condition (and (at start (robot_in ?v ?from)) (at start (cubicle ?to))
                    (at start (not (= ?from ?to))))
    :effect (and (at start (not (robot_in ?v ?from)))
                 (at start (increase (triggered ?from ?to) 1))
                 (at end (robot_in ?v ?to))
                 (at end (assign (triggered ?from ?to) 0))
                 (at end (increase (act-cost) (external)))
                 (at end (increase (goal-trace) (bound)))))
  (:durative-action collect_document
    :parameters (?v - robot ?r - region)
    :duration (= ?duration 20)
    :condition (and (at start (robot_in ?v ?r)) (at start (> (get ?r) 0))
                    (over all (robot_in ?v ?r)))
    :effect (and (at end (collected ?r)) (at end (increase (act-cost) 4))))
  (:durative-action goto_lift
    :parameters (?v - robot ?from ?to - region)
    :duration (= ?duration 100)
    :condition (and (at start (robot_in ?v ?from)) (at start (lift ?to)))
    :effect (and (at start (not (robot_in ?v ?from)))
                 (at start (increase (triggered ?from ?to) 1))
                 (at end (reached ?to))
                 (at end (assign (triggered ?from ?to) 0))
                 (at end (increase (act-cost) (external))))))
